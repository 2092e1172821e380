# PF-OAPP, drivable on any SUMO highway scenario: the default of `--planner pf-oapp`.
# The paper's method (paper/pf-oapp.yaml) with five documented additions, the same for
# PF-CS, PF-SP and PF-OAPP (docs/scenario-format.md, docs/equations.md):
#  - a local path the car can drive (curvature at most a / v^2), where the paper's follows
#    the field's heading at once;
#  - a desired speed (the road's limit ahead times the vehicle's speed factor, capped by its
#    top speed and by the curve speed ahead) tracked through Eq. 9, so the ego accelerates
#    from standstill (up to 30 % lower while the route pulls it to another lane);
#  - a longitudinal RSS safety floor: never faster than the RSS distance to a laterally
#    unsafe leader (or the end of a lane it must leave) allows; obstacles behind do not
#    push it forward;
#  - RSS's lateral proper response: no path heading towards a car beside the ego that
#    violates RSS and moves sideways towards it;
#  - route following: a lateral pull towards the lane that continues the route as the end
#    of the ego's lane nears, with the dividers in between open (Eq. 3 ridges removed).
# Formulas and reasons: docs/equations.md, "Our extensions (drivable sets)".
extends: paper/pf-oapp.yaml
planner:
  max_lateral_accel_mps2: 4.0  # [m/s^2] largest lateral acceleration of the local path
  desired_speed_gain_per_s: 0.5  # [1/s] rate at which the speed reference tracks the desired speed
  rss_floor: true              # [-] RSS longitudinal safety floor; no push from obstacles behind
  rss_lateral_response: true   # [-] never head towards a car beside that violates RSS and moves towards the ego
field:
  route_force: 1.0             # [field units / m] largest pull towards the route's lane
  route_width_m: 1.0           # [m] lateral distance over which the pull saturates
