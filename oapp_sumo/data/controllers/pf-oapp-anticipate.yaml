# pf-oapp-anticipate: our extension beyond the paper, the default of
# `--planner pf-oapp-anticipate`. pf-oapp.yaml plus phantom vehicles in the blind area: in
# each lane near the ego that a blind area intersects, a car at the area's nearest boundary,
# at the occluder's speed, that may start an abrupt lane change towards the ego at any
# moment. Phantoms exert no force (the path is PF-OAPP's); they only bound the speed
# reference so that such an emergence would find the ego RSS-safe, or needing at most
# rss.brake_min_mps2 for one planner step to become so (the RSS floor's response).
# Phantoms in the shadows behind and beside the ego keep those ahead from slowing it so much
# that such a car, cutting in, would land beside it (which braking cannot avoid).
# A real car that becomes RSS-unsafe ahead is answered with the braking that avoids the
# collision (at least b_min), not at once with the vehicle's limit; one seen cutting in
# from behind or beside may make the ego accelerate out of its way.
# Formulas and reasons: docs/equations.md, "pf-oapp-anticipate"; oapp_sumo/core/phantom.py.
extends: pf-oapp.yaml
planner:
  name: pf-oapp-anticipate
phantoms:
  length_m: 4.5                # [m] size of a phantom car
  width_m: 1.8                 # [m]
  lanes_each_side: 2           # [-] lanes on each side of the ego's that get phantoms
  range_m: 150.0               # [m] farthest phantom (rear bumper) ahead of the sensor
  clearance_m: 1.0             # [m] free gap to a perceived vehicle in the lanes it occupies or crosses
  speed_source: occluder       # [-] occluder | lane: the phantom's speed
  criterion: rss_response      # [-] rss_response | rss | brake_min: what an emergence may ask of the ego
  decel_mps2: 3.0              # [m/s^2] largest deceleration the phantoms alone ask for
  sensor_ahead_m: 2.2          # [m] the sensor ahead of the CoG (the scenario's sensor.mount_x_m)
  behind_m: 50.0               # [m] reach of the phantoms behind/beside the ego (0: none)
  lateral_speed_mps: 3.5       # [m/s] their lane change towards the ego: the phantoms ahead may
                               #     not slow the ego below v_p - gap * v_lat / side gap; a real
                               #     car cutting in (escape_cut_ins) is judged at no less than it,
                               #     since one starting its change moves in slower than it soon will
  graded_response: true        # [-] approach the RSS floor braking with what avoids the collision,
                               #     clip(v^2 / (2 (g + v_f^2 / 2 b_max)), b_min, b_max), not at once
  escape_cut_ins: true         # [-] a car seen cutting in from behind/beside may make the ego
                               #     speed up past the RSS floor (never past the speed from which
                               #     braking with b_max still stops it behind its leader), or brake
                               #     with b_min to let it pass where that leaves more room whether
                               #     the car keeps its speed or brakes with up to b_max, when it
                               #     reaches the ego's side at max(measured, lateral_speed_mps)
