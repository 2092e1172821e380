# PF-SP, drivable on any SUMO highway scenario: pf-oapp.yaml without the occlusion-aware
# reweighting (potential-field path and speed planning, paper ref. [Wu2022]).
extends: pf-oapp.yaml
planner:
  name: pf-sp
  occlusion_aware: false       # [-] no Eqs. 7-8 weights
