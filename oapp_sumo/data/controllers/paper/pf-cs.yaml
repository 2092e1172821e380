# PF-CS: PF-SP with the speed held constant (potential-field path, constant speed, paper
# ref. [Lin2022]). Everything else is inherited from pf-oapp.yaml.
extends: pf-oapp.yaml
planner:
  name: pf-cs
  speed_mode: constant         # [-] hold cruise_speed_mps (the ego's speed at start)
  occlusion_aware: false       # [-] no Eqs. 7-8 weights
