# Study used by benchmarks/study_sublane.py: the density study's road and timing (2 km of the
# straight three-lane road, 10 s warm-up, 40 s measured, PF-OAPP) at three densities, with
# six times its rate of forced two-lane changes, so that every run has a few to measure.
# The script runs it twice on the same seeds: with SUMO's sublane model (lateral_resolution_m
# 0.25, the behaviour before) and without it (null, the default).
name: sublane-bench
seed: 2024
road:
  network: ../networks/straight/straight.net.xml
  length_m: 2000.0                        # [m]
densities_veh_per_km_lane: [10, 25, 40]   # [veh/km/lane]
planners: [../controllers/pf-oapp.yaml]
seeds: 3
warmup_s: 10.0                            # [s]
duration_s: 40.0                          # [s]
lane_changes:
  rate_per_veh_h: 120.0                   # [1/(veh h)]
