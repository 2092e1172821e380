# PF-OAPP with a drivable local path, for traffic studies (scenarios/density-study.yaml).
# The paper's planners (../pf-oapp.yaml) follow the field's heading at once, however abruptly
# it changes; in dense traffic with forced lane changes that asks for more than the tyres can
# give and the ego spins off the road within seconds. Here the local path starts at the ego's
# heading and turns with a curvature of at most a / v^2. Everything else is ../pf-oapp.yaml.
extends: ../pf-oapp.yaml
planner:
  max_lateral_accel_mps2: 4.0  # [m/s^2] largest lateral acceleration of the local path
