# PF-CS, drivable on any SUMO highway scenario: pf-sp.yaml with a constant speed reference
# (potential-field path, paper ref. [Lin2022]); it cruises at the desired speed, under the
# same RSS safety floor as PF-SP and PF-OAPP.
extends: pf-sp.yaml
planner:
  name: pf-cs
  speed_mode: constant         # [-] the field's F_x does not set the speed
