# PF-CS with a drivable local path: traffic/pf-sp.yaml with the speed held constant.
extends: pf-oapp.yaml
planner:
  name: pf-cs
  speed_mode: constant         # [-] hold cruise_speed_mps (the ego's speed at start)
  occlusion_aware: false       # [-] no Eqs. 7-8 weights
