# The paper's PF-OAPP (Sec. III) and its tracking controller, exactly as the paper has it:
# the local path follows the field's heading at once, no safety floor, no desired speed, no
# route following. `oapp-sumo reproduce` and the paper scenarios use this set
# (`--planner paper-pf-oapp`); the drivable default `../pf-oapp.yaml` extends it and changes
# only the documented keys of docs/scenario-format.md. Every key carries its unit.
# pf-sp.yaml and pf-cs.yaml extend this file and change only the two switches in `planner`.
# The paper gives none of these values; docs/equations.md says why each was chosen.

planner:
  name: pf-oapp
  speed_mode: field            # [-] "field": speed reference of Eqs. 9-10; "constant": hold speed
  occlusion_aware: true        # [-] apply the Eqs. 7-8 weights to obstacles emerged from the blind area
  cruise_speed_mps: null       # [m/s] speed held in "constant" mode; null: the ego's speed at start
  horizon_s: 2.0               # [s] length of the local path in time
  path_dt_s: 0.1               # [s] time between waypoints of the local path
  alpha2_rate_per_s: 2.0       # [1/s] rate limit of alpha2 (its jump at D_y = sigma_y)
  max_lateral_accel_mps2: null # [m/s^2] curvature limit a / v^2 of the local path; null: none (the paper)
  desired_speed_gain_per_s: null # [1/s] track the desired speed (our extension); null: the paper's Eq. 9 alone
  rss_floor: false             # [-] longitudinal RSS safety floor (our extension); false: the paper
  rss_lateral_response: false  # [-] RSS lateral proper response (our extension); false: the paper

field:                         # potential field, Eqs. 1-6 (potentials in field units)
  attraction_gain: 0.29        # [field units / m^2] lambda of Eq. 1
  preview_distance_m: 30.0     # [m] receding goal ahead of the ego; F_AT = lambda * D_p = 8.7
  edge_gain: 0.05              # [field units * m^2] xi of Eq. 2
  edge_min_clearance_m: 0.05   # [m] clearance below which the edge term continues linearly
  edge_cutoff_m: 0.8           # [m] clearance beyond which the edge term is zero (null: none)
  divider_amplitude: 1.2       # [field units] A_LD of Eq. 3 (calibrated, docs/reproduction.md)
  divider_width_m: 0.5833      # [m] Gaussian width s of a divider ridge (lane width / 6)
  edge_markings: true          # [-] also a divider ridge on each edge line: every lane centre is an equilibrium
  obstacle_amplitude: 8.52     # [field units] A_OB of Eq. 4 (calibrated, docs/reproduction.md)
  epsilon: 0.05                # [-] value of the obstacle Gaussian on the RSS boundary, in (0, 1)
  sigma_min_m: 0.1             # [m] floor of the RSS safe distances
  fx_floor: 0.001              # [field units / m] smallest F_x in the heading of Eq. 6
  heading_max_rad: 0.5236      # [rad] largest |desired heading| relative to the road (30 deg)
  local_minimum_ratio: 0.1     # [-] local minimum when F_x < ratio * F_AT
  route_force: 0.0             # [field units / m] pull towards the lane that continues the route (our extension); 0: off
  route_width_m: 1.0           # [m] lateral distance over which that pull saturates

rss:                           # RSS safe distances (defaults of Intel's ad-rss-lib)
  response_time_s: 1.0         # [s] rho
  accel_max_mps2: 3.5          # [m/s^2] longitudinal acceleration during the response time
  brake_min_mps2: 4.0          # [m/s^2] minimum braking of the rear car
  brake_max_mps2: 8.0          # [m/s^2] maximum braking of the front car
  lat_accel_max_mps2: 0.2      # [m/s^2] lateral acceleration during the response time
  lat_brake_min_mps2: 0.8      # [m/s^2] minimum lateral braking
  lat_margin_m: 0.1            # [m] lateral fluctuation margin mu (the paper's zeta)

speed:                         # speed reference, Eqs. 9-10 (criterion force = lambda * D_p)
  virtual_mass: 0.0249         # [field units / m per m/s^2] M_v of Eq. 9 (calibrated)
  brake_max_mps2: 8.0          # [m/s^2] largest desired deceleration
  accel_max_mps2: 3.5          # [m/s^2] largest desired acceleration
  friction_mu: 0.8             # [-] friction in the curve speed limit sqrt(mu g / |kappa|)
  g_mps2: 9.81                 # [m/s^2] gravitational acceleration
  speed_limit_mps: 33.33       # [m/s] expressway speed limit
  curvature_eps_1pm: 0.0001    # [1/m] |kappa| below this counts as straight
  sample_time_s: 0.5           # [s] T of Eq. 10: V* = V + a_des * T

perception:                    # labels visible / occluded / emerged (oapp_sumo/core/perception.py)
  emerged_clear_after_s: 3.0   # [s] EMERGED is cleared after this long RSS-safe (calibrated)
  min_occluded_s: 0.1          # [s] shortest occlusion whose end counts as an emergence
  occlusion_angle_tol_rad: 1.0e-6  # [rad] uncovered angle up to which a box counts as hidden

controller:                    # tracking controller (oapp_sumo/core/control.py): LQR + speed PI
  steer_max_rad: 0.17453       # [rad] hard front-steering limit (10 deg)
  steer_rate_max_rps: 0.5236   # [rad/s] steering-rate limit (30 deg/s)
  lqr_q_cross_track_1pm2: 0.1  # [1/m^2] LQR weight on the cross-track error
  lqr_q_cross_track_rate_s2pm2: 0.0  # [s^2/m^2] LQR weight on its rate
  lqr_q_heading_1prad2: 30.0   # [1/rad^2] LQR weight on the heading error
  lqr_q_heading_rate_s2prad2: 3.55 # [s^2/rad^2] LQR weight on its rate (damping; calibrated)
  lqr_r_steer_1prad2: 100.0    # [1/rad^2] LQR weight on the steering angle
  preview_time_s: 0.2          # [s] curvature feedforward read v * preview ahead
  schedule_min_speed_mps: 2.0  # [m/s] lowest speed of the LQR gain schedule
  schedule_max_speed_mps: 60.0 # [m/s] highest speed of the LQR gain schedule
  schedule_step_mps: 0.5       # [m/s] spacing of the gain schedule
  speed_kp_1ps: 2.0            # [1/s] speed loop P gain (= 1 / speed.sample_time_s: a = a_des)
  speed_ki_1ps2: 0.0           # [1/s^2] speed loop I gain
  accel_max_mps2: 3.5          # [m/s^2] largest commanded acceleration
  brake_max_mps2: 8.0          # [m/s^2] largest commanded deceleration

vehicle:                       # dynamic bicycle model (oapp_sumo/core/dynamics.py), a mid-size car
  mass_kg: 1500.0              # [kg]
  yaw_inertia_kgm2: 2500.0     # [kg m^2]
  lf_m: 1.2                    # [m] CoG to front axle
  lr_m: 1.6                    # [m] CoG to rear axle
  cornering_stiffness_front_n_per_rad: 80000.0  # [N/rad] per axle
  cornering_stiffness_rear_n_per_rad: 90000.0   # [N/rad] per axle
  length_m: 4.5                # [m]
  width_m: 1.8                 # [m]
  dist_cog_to_front_bumper_m: 2.2  # [m] CoG to front bumper (SUMO's reference point)
  tyre_model: saturated        # [-] "linear" or "saturated" (lateral force <= mu Fz per axle)
  friction_mu: 1.0             # [-] tyre-road friction
  kinematic_below_mps: 2.0     # [m/s] below this the model blends into the kinematic bicycle
  substep_s: 0.005             # [s] RK4 sub-step inside one SUMO step
