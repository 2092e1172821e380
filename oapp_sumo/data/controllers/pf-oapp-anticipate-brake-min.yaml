# pf-oapp-anticipate with the loose criterion: an emergence of a phantom may need at most
# rss.brake_min_mps2 of the ego to avoid hitting it (the phantom keeps its speed, the ego
# does not accelerate during the response time), instead of finding it RSS-safe.
# A variant for the occlusion study (docs/occlusion.md), not a default.
extends: pf-oapp-anticipate.yaml
planner:
  name: pf-oapp-anticipate-brake-min
phantoms:
  criterion: brake_min         # [-] rss_response | rss | brake_min
