# The paper's occlusion scenario (Lin et al., Sec. IV): the ego (lane 0, x = 10 m, 30 m/s)
# approaches an occluding car in lane 1 (x = 80 m, 26 m/s); a car hidden behind it in lane 2
# (x = 115 m, 27 m/s) makes an abrupt, continuous two-lane change into the ego's lane.
name: paper-occlusion
network: ../networks/straight/straight.net.xml
additional: [../routes/vtypes.add.xml]
routes: [../routes/paper-occlusion.rou.xml]
step_length_s: 0.05          # [s]
duration_s: 25.0             # [s]
seed: 42
ego:
  id: ego
  planner: paper-pf-oapp       # the paper's exact set (controllers/paper/pf-oapp.yaml)
  # Leaving the road does not end the run, as in the paper: its PF-CS and PF-SP deviate by
  # 11.46 m and 11.07 m, more than the 8.75 m from lane 0's centre to the far edge of this
  # three-lane road (3.5 m lanes), so its cars drove on off the carriageway. summary.json
  # still records when the ego left the road (left_road_at_s).
  off_road_end_m: null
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
