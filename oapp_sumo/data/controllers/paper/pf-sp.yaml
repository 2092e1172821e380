# PF-SP: PF-OAPP with the occlusion-aware reweighting switched off (potential-field path and
# speed planning, paper ref. [Wu2022]). Everything else is inherited from pf-oapp.yaml.
extends: pf-oapp.yaml
planner:
  name: pf-sp
  occlusion_aware: false       # [-] no Eqs. 7-8 weights
