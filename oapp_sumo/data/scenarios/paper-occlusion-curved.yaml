# The paper's occlusion scenario on the curved expressway: the same three vehicles, shifted
# 1290 m so that the encounter happens on the approach to and inside a 400 m radius left bend
# (networks/README.md).
name: paper-occlusion-curved
network: ../networks/curved/curved.net.xml
additional: [../routes/vtypes.add.xml]
routes: [../routes/paper-occlusion-curved.rou.xml]
step_length_s: 0.05          # [s]
duration_s: 25.0             # [s]
seed: 42
ego:
  id: ego
  planner: paper-pf-oapp       # the paper's exact set (controllers/paper/pf-oapp.yaml)
sensor:
  range_m: 200.0             # [m]
  fov_deg: 360.0             # [deg]
  mount_x_m: 2.2             # [m] ahead of the CoG: the front bumper
  mount_y_m: 0.0             # [m]
events:
  - vehicle: hidden
    action: lane_change
    when: {at_s: 9.0}        # [s]
    to_lane: 0
    lateral_speed_mps: 2.5   # [m/s]
