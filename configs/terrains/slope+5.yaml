name: slope+5
description: Rough ground rising at +5 degrees along the course (uphill), the paper's terrain 3.
surface:
  friction: 0.9       # rubber feet on a textured board: a little under the rubber mat
  slope_deg: 5        # positive: the course climbs
  # A seeded heightfield: bumps about 8 cm across, heights of sd 3 mm (about +-6 mm), the
  # same ground (seed 0) under every repeat, as the real rough board is.
  roughness: {bump_height_m: 0.006, bump_size_m: 0.08, seed: 0}
course:
  start_xy_m: [0.0, 0.0]
  start_heading_deg: 0
  goal_xy_m: [1.0, 0.0]     # 1 m ahead, as in the paper
  acceptance_radius_m: 0.20
  timeout_s: 90
search_space:
  # The paper tunes p = [A_K, A_B, T] on land. Degrees and seconds.
  tuned:
    A_K: {low: 10, high: 35}
    A_B: {low: 0, high: 40}
    T: {low: 2, high: 6}
  fixed:
    A_H: 30        # hip amplitude, deg
    N_dphi: 1.0    # one complete body wave head to tail
# A hand-picked gait, the paper's "hand-tuned" column.
baseline: {A_K: 20, A_B: 15, T: 4}
evaluation:
  repeats: 3            # the paper ran every point 3 times and used the mean speed
  control_rate_hz: 30   # the overhead camera's frame rate
  fall_limit_deg: 60
optimiser:
  budget: 15            # K_E
  seed_points: 3        # K_S
  deterministic: false  # K_D
  sampler: gp
guidance:
  # Paper: K_p in [0.8, 0.9], K_d in [0.1, 0.25], hand-tuned.
  kp_body: 0.85
  kd_body: 0.15
  kp_legs: 0.85
  kd_legs: 0.15
  body_limit_deg: 15
  legs_limit_deg: 10
noise:
  # What varies between repeats in simulation (standard deviations), all from the run's seed.
  start_position_m: 0.01     # the robot put down by hand on a taped start mark
  start_heading_deg: 2       # and aimed by eye
  friction_rel: 0.05         # dust and wear change the floor's grip by a few per cent
  marker_position_m: 0.002   # a colour blob's centroid from an overhead camera at ~2 mm/px
  command_latency_s: 0.0     # off; set to the radio link's measured delay to study it
