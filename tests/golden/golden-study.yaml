# A tiny traffic study whose outputs the golden test pins (tests/test_golden.py): one density,
# PF-SP and PF-OAPP with the drivable traffic sets, one seed, traces kept.
name: golden-study
seed: 7                                     # [-]
road:
  network: ../../networks/straight/straight.net.xml
  length_m: 800.0                           # [m]
densities_veh_per_km_lane: [30]             # [veh/km/lane]
planners:
  - ../../controllers/pf-sp.yaml
  - ../../controllers/pf-oapp.yaml
seeds: 1                                    # [-]
warmup_s: 5.0                               # [s]
duration_s: 12.0                            # [s]
step_length_s: 0.05                         # [s]
lateral_resolution_m: null                  # [m] the default: no sublane model
traffic:
  truck_share: 0.15                         # [-]
  truck_lanes: [0, 1]
  speed_factor: {mean: 1.0, std: 0.1, min: 0.8, max: 1.2}
lane_changes:
  rate_per_veh_h: 600.0                     # [1/(veh h)] 4 forced changes in the 12 s (60 made none)
  cut_in_share: 0.5                         # [-]
  lateral_speed_mps: {mean: 2.5, std: 0.5, min: 1.5, max: 3.5}   # [m/s]
  zone_ahead_m: 150.0                       # [m]
  zone_behind_m: 50.0                       # [m]
  cut_in_min_gap_m: 10.0                    # [m]
  cut_in_max_gap_m: 100.0                   # [m]
  clearance_m: 3.0                          # [m]
ego:
  start_pos_m: 100.0                        # [m]
  lane: 1
sensor:
  range_m: 200.0                            # [m]
  fov_deg: 360.0                            # [deg]
metrics:
  hard_braking_mps2: 4.0                    # [m/s^2]
  density_sample_s: 1.0                     # [s]
  local_window_m: 200.0                     # [m]
outputs:
  fcd: none
  trace: true
  ssm: false
  routes: true
