# Study used by benchmarks/study_throughput.py: 2 densities x 3 planners x 4 seeds = 24 runs,
# dense enough that most runs last their whole 20 s (lighter traffic ends many runs early,
# when the ego leaves the road).
name: throughput
seed: 7
road:
  network: ../networks/straight/straight.net.xml
  length_m: 800.0                         # [m]
densities_veh_per_km_lane: [25, 35]       # [veh/km/lane]
planners: [pf-cs, pf-sp, pf-oapp]
seeds: 4
warmup_s: 5.0                             # [s]
duration_s: 15.0                          # [s]
