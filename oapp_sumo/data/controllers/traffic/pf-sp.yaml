# PF-SP with a drivable local path: traffic/pf-oapp.yaml with the reweighting switched off.
extends: pf-oapp.yaml
planner:
  name: pf-sp
  occlusion_aware: false       # [-] no Eqs. 7-8 weights
