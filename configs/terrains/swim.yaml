name: swim
description: Swimming near the surface of still water by body undulation alone, the paper's terrain 5.
surface:
  friction: 0.5        # the pool floor, should the robot touch it
  slope_deg: 0
  roughness: {bump_height_m: 0.0, bump_size_m: 0.05}
  water:
    # Per-link hydrodynamics (allibot_cli/backends/sim/hydro.py), hand-tuned as in the paper
    # to match the robot roughly: undulating at A_B = 30 deg, T = 2 s it swims ~3 cm/s,
    # at 40 deg and 1.5 s ~7 cm/s.
    surface_height_m: 0.12     # water surface above the pool floor
    density_kg_m3: 1000        # fresh water
    # Linear drag per metre of link length and per unit speed (N*s/m^2), in the link frame.
    # The lateral/axial ratio of 40 follows FARMS (30-50): anisotropy is what turns a body
    # wave into thrust.
    drag_axial_n_s_m2: 1.0
    drag_lateral_n_s_m2: 40.0
    drag_vertical_n_s_m2: 40.0
    roll_drag_n_s: 0.1         # N*m*s per m of link length: roll damping about the long axis
    leg_drag_ratio: 0.1        # legs are ~1/5 of the body's width and short: drag scaled down
    added_mass_lateral: 0.6    # fraction of the displaced water mass added on the lateral axis
course:
  start_xy_m: [0.0, 0.0]
  start_heading_deg: 0
  goal_xy_m: [1.0, 0.0]
  acceptance_radius_m: 0.20
  timeout_s: 90
search_space:
  # The paper tunes p = [A_B, T] for swimming; the legs are held still.
  tuned:
    A_B: {low: 0, high: 40}
    T: {low: 1, high: 6}
  fixed:
    A_H: 0
    A_K: 0
    N_dphi: 1.0
baseline: {A_B: 20, T: 3}
evaluation:
  repeats: 3
  control_rate_hz: 30
  fall_limit_deg: 90
optimiser:
  budget: 15
  seed_points: 3
  deterministic: false
  sampler: gp
guidance:
  kp_body: 0.85
  kd_body: 0.15
  kp_legs: 0.0         # legs do not steer in water
  kd_legs: 0.0
  body_limit_deg: 15
  legs_limit_deg: 0
noise:
  # What varies between repeats in simulation (standard deviations), all from the run's seed.
  start_position_m: 0.01     # the robot put down by hand on a taped start mark
  start_heading_deg: 2       # and aimed by eye
  friction_rel: 0.0          # nothing touches the pool floor
  marker_position_m: 0.002   # a colour blob's centroid from an overhead camera at ~2 mm/px
  command_latency_s: 0.0     # off; set to the radio link's measured delay to study it
