# pf-oapp-anticipate-rear-hold as the occlusion study runs it (scenarios/occlusion-study-rear-floor.yaml,
# docs/occlusion.md): ../pf-oapp-anticipate-rear-hold.yaml without the RSS lateral proper response,
# like the study's other sets. Not a default.
extends: ../pf-oapp-anticipate-rear-hold.yaml
planner:
  rss_lateral_response: false  # [-] off: the study isolates occlusion awareness
