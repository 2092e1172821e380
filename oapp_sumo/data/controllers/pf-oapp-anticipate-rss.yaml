# pf-oapp-anticipate with the strict criterion: an emergence of a phantom must find the ego
# RSS-safe (v <= max_safe_speed(gap, v_phantom)), with no step of brake_min allowed.
# A variant for the occlusion study (docs/occlusion.md), not a default.
extends: pf-oapp-anticipate.yaml
planner:
  name: pf-oapp-anticipate-rss
phantoms:
  criterion: rss               # [-] rss_response | rss | brake_min
