# pf-oapp-anticipate with rule 10's floor held at the ego's present speed (docs/occlusion.md,
# "Where the RSS-unsafe emergences happen"): what may cut in from behind or beside may hold
# the ego at its present speed against the phantoms ahead, but never makes it accelerate past
# their bound. Fewer RSS-unsafe emergences ahead, at some cost in speed and side swipes from
# behind; a comparison set, not a default.
extends: pf-oapp-anticipate.yaml
planner:
  name: pf-oapp-anticipate-rear-hold
phantoms:
  rear_floor: hold             # [-] full | hold | off: how rule 10's floor acts on the phantoms' bound
