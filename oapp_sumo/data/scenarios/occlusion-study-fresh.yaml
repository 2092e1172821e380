# Occlusion study on fresh seeds (docs/occlusion.md, "fresh seeds"): scenarios/occlusion-study.yaml
# with another study seed (2027 instead of 2026, so every run's traffic, SUMO and lane-change
# seeds differ) and only PF-OAPP and pf-oapp-anticipate, with its rear-floor variants: an
# independent check of rules 11-12, which were derived from the study's own seeds, and of
# rule 10's floor held or off (phantoms.rear_floor, scenarios/occlusion-study-rear-floor.yaml).
# 2 densities x 4 planners x 18 seeds = 144 runs.
#   oapp-sumo study scenarios/occlusion-study-fresh.yaml --workers 2
name: occlusion-study-fresh
seed: 2027                                  # [-] the study's seed; every run's seeds derive from it
road:
  network: ../networks/straight/straight.net.xml
  length_m: 1500.0                          # [m] traffic on the first 1.5 km of the 4 km road
densities_veh_per_km_lane: [15, 25]         # [veh/km/lane] target densities
planners:                                   # as in the study: without the RSS lateral response
  - ../controllers/occlusion-study/pf-oapp.yaml
  - ../controllers/occlusion-study/pf-oapp-anticipate.yaml
  - ../controllers/occlusion-study/pf-oapp-anticipate-rear-hold.yaml    # phantoms.rear_floor: hold
  - ../controllers/occlusion-study/pf-oapp-anticipate-rear-off.yaml     # phantoms.rear_floor: off
seeds: 18                                   # [-] runs per density x planner
warmup_s: 8.0                               # [s] traffic only; then the ego enters
duration_s: 25.0                            # [s] measured, ego under control
step_length_s: 0.05                         # [s]
lateral_resolution_m: 0.25                  # [m] SUMO sublane model
traffic:
  truck_share: 0.25                         # [-] trucks among the human vehicles: many occluders
  truck_lanes: [1]                          # all in the middle lane (three in four of its vehicles)
  speed_factor: {mean: 1.0, std: 0.1, min: 0.8, max: 1.2}   # [-] desired speed / limit
lane_changes:
  rate_per_veh_h: 600.0                     # [1/(veh h)] forced two-lane changes per candidate
  cut_in_share: 1.0                         # [-] every event a cut-in from behind an occluder when one is possible
  lateral_speed_mps: {mean: 2.5, std: 0.5, min: 1.5, max: 3.5}   # [m/s]
  zone_ahead_m: 150.0                       # [m] candidates ahead of the ego
  zone_behind_m: 50.0                       # [m] and behind it
  cut_in_min_gap_m: 10.0                    # [m] bumper gap ahead of the ego for a cut-in
  cut_in_max_gap_m: 120.0                   # [m]
  clearance_m: 3.0                          # [m] free gap needed in the crossed lanes
ego:
  start_pos_m: 100.0                        # [m] where its slot car starts at t = 0
  lane: 0                                   # rightmost: hidden cars cut in from lane 2 past the trucks of lane 1
sensor:
  range_m: 200.0                            # [m]
  fov_deg: 360.0                            # [deg]
metrics:
  hard_braking_mps2: 4.0                    # [m/s^2]
  density_sample_s: 1.0                     # [s]
  local_window_m: 200.0                     # [m]
  decel_settle_s: 3.0                       # [s] peak deceleration measured from 3 s after the ego's entry
outputs:
  fcd: none                                 # none | xml.gz | parquet
  trace: false
  ssm: false
  routes: false
