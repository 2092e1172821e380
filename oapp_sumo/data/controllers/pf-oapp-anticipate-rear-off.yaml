# pf-oapp-anticipate without rule 10 (docs/occlusion.md, "Where the RSS-unsafe emergences
# happen"): nothing behind or beside the ego undoes the phantoms' bound ahead; rules 9, 11 and
# 12 unchanged. The fewest RSS-unsafe emergences ahead, and side swipes from behind come back;
# a comparison set, not a default.
extends: pf-oapp-anticipate.yaml
planner:
  name: pf-oapp-anticipate-rear-off
phantoms:
  rear_floor: "off"            # [-] full | hold | off: how rule 10's floor acts on the phantoms' bound
