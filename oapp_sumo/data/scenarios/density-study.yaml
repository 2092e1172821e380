# Traffic-density study (format: docs/study-format.md): how often occlusion bites in traffic,
# and what PF-OAPP buys over PF-CS and PF-SP, from light to dense traffic on the straight
# three-lane expressway. 4 densities x 3 planners x 10 seeds = 120 runs; the three planners of
# a (density, seed) meet the same traffic.
#   oapp-sumo study scenarios/density-study.yaml            # the whole study
#   oapp-sumo study scenarios/density-study.yaml --quick    # 12 short runs (CI size)
name: density-study
seed: 2024                                  # [-] the study's seed; every run's seeds derive from it
road:
  network: ../networks/straight/straight.net.xml
  length_m: 1800.0                          # [m] traffic on the first 1.8 km of the 4 km road
densities_veh_per_km_lane: [10, 20, 30, 40] # [veh/km/lane] target densities
planners:                                   # the drivable default sets
  - ../controllers/pf-cs.yaml
  - ../controllers/pf-sp.yaml
  - ../controllers/pf-oapp.yaml
seeds: 10                                   # [-] runs per density x planner
warmup_s: 10.0                              # [s] traffic only; then the ego enters
duration_s: 40.0                            # [s] measured, ego under control
step_length_s: 0.05                         # [s]
lateral_resolution_m: null                  # [m] null: SUMO's default lane-change model (fast);
                                            #     0.25: the sublane model, 5-15x slower
traffic:
  truck_share: 0.15                         # [-] trucks among the human vehicles
  truck_lanes: [0, 1]                       # lanes trucks use (0 rightmost)
  speed_factor: {mean: 1.0, std: 0.1, min: 0.8, max: 1.2}   # [-] desired speed / limit
lane_changes:
  rate_per_veh_h: 20.0                      # [1/(veh h)] forced two-lane changes per candidate
  cut_in_share: 0.5                         # [-] share of them cutting in from behind an occluder
  lateral_speed_mps: {mean: 2.5, std: 0.5, min: 1.5, max: 3.5}   # [m/s]
  zone_ahead_m: 150.0                       # [m] candidates ahead of the ego
  zone_behind_m: 50.0                       # [m] and behind it
  cut_in_min_gap_m: 10.0                    # [m] bumper gap ahead of the ego for a cut-in
  cut_in_max_gap_m: 100.0                   # [m]
  clearance_m: 3.0                          # [m] free gap needed in the crossed lanes
ego:
  start_pos_m: 100.0                        # [m] where its slot car starts at t = 0
  lane: null                                # random lane per seed
sensor:
  range_m: 200.0                            # [m]
  fov_deg: 360.0                            # [deg]
metrics:
  hard_braking_mps2: 4.0                    # [m/s^2]
  density_sample_s: 1.0                     # [s]
  local_window_m: 200.0                     # [m]
outputs:
  fcd: none                                 # none | xml.gz | parquet
  trace: false
  ssm: false
  routes: true
quick:                                      # --quick: small enough for CI
  road: {length_m: 800.0}                   # [m]
  densities_veh_per_km_lane: [10, 30]       # [veh/km/lane]
  seeds: 2
  warmup_s: 5.0                             # [s]
  duration_s: 15.0                          # [s]
