# Safety study (format: docs/study-format.md; results: docs/safety.md): how often each planner
# collides, is at fault (RSS blame), violates RSS, how close it gets (minimum TTC) and leaves
# its lane unplanned, in the density study's traffic with cut-ins from behind occluders, in
# short runs so that many fit: 3 densities x 3 planners x 84 seeds = 756 runs, 252 per planner
# (>= 245: with no event the 95 % upper bound is then <= 1.5 %; 20 s measured at 10 Hz;
# 1.9 CPU-s per run measured, results in docs/safety.md).
#   oapp-sumo study scenarios/safety-study.yaml --out runs/safety-study --workers 2
#   oapp-sumo study scenarios/safety-study.yaml --out runs/safety-study --resume   # continue
name: safety-study
seed: 2025                                  # [-] the study's seed; every run's seeds derive from it
road:
  network: ../networks/straight-short/straight-short.net.xml
  length_m: 1000.0                          # [m] traffic on the first 1 km of the 1.2 km road
densities_veh_per_km_lane: [15, 25, 35]     # [veh/km/lane] target densities
planners:                                   # the drivable default sets
  - ../controllers/pf-cs.yaml
  - ../controllers/pf-sp.yaml
  - ../controllers/pf-oapp.yaml
seeds: 84                                   # [-] runs per density x planner
warmup_s: 5.0                               # [s] traffic only; then the ego enters
duration_s: 20.0                            # [s] measured, ego under control
step_length_s: 0.1                          # [s] SUMO step and planning period (10 Hz)
lateral_resolution_m: 0.25                  # [m] SUMO sublane model
run_timeout_s: 600.0                        # [s] a run stuck this long is recorded as failed
traffic:
  truck_share: 0.3                          # [-] trucks among the human vehicles (the occluders)
  truck_lanes: [0, 1]                       # lanes trucks use (0 rightmost)
  speed_factor: {mean: 1.0, std: 0.1, min: 0.8, max: 1.2}   # [-] desired speed / limit
lane_changes:
  rate_per_veh_h: 600.0                     # [1/(veh h)] forced two-lane changes per candidate
  cut_in_share: 0.9                         # [-] share of them cutting in from behind an occluder
  lateral_speed_mps: {mean: 2.5, std: 0.5, min: 1.5, max: 3.5}   # [m/s]
  zone_ahead_m: 150.0                       # [m] candidates ahead of the ego
  zone_behind_m: 50.0                       # [m] and behind it
  cut_in_min_gap_m: 10.0                    # [m] bumper gap ahead of the ego for a cut-in
  cut_in_max_gap_m: 100.0                   # [m]
  clearance_m: 3.0                          # [m] free gap needed in the crossed lanes
ego:
  start_pos_m: 100.0                        # [m] where its slot car starts at t = 0
  lane: 2                                   # the left lane: cut-ins come from lane 0 behind
                                            # the trucks of lane 1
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
  routes: false
quick:                                      # --quick: a handful of runs to time the study
  seeds: 1
