# The paper's experiment: a lab room of 35 m² with a carpet floor and three groups of boxes
# between the robot's start and the goal, 5 m ahead.
name: paper_room
description: >-
  The Field Based Navigator paper's experiment: a 7 x 5 m room (35 m²) with walls, a carpet
  floor, and three groups of cardboard boxes between the start and the goal.
room:
  size_m: [7.0, 5.0]
  floor: {texture: carpet, seed: 7, tile_size_m: 0.3, mean_intensity: 0.55, contrast: 0.35}
  walls: {height_m: 1.0, thickness_m: 0.05, intensity: 0.75}
lights:
  - {type: ambient, intensity: 0.35}
  - {type: directional, direction: [0.3, 0.2, -1.0], intensity: 0.65}
obstacles:
  # Group 1, 1.4 m ahead: two boxes either side of the straight line, 0.42 m apart at their
  # nearest corners (the robot is 0.34 m wide).
  - {shape: box, name: crate_1a, position_m: [-1.1, 0.45], yaw_deg: 15, size_m: [0.4, 0.3, 0.35], intensity: 0.8, pattern: noise, pattern_scale_m: 0.03, pattern_seed: 3}
  - {shape: box, name: crate_1b, position_m: [-1.2, -0.35], yaw_deg: -5, size_m: [0.35, 0.35, 0.3], intensity: 0.7, pattern: noise, pattern_seed: 4}
  # Group 2, mid-room: a wide box on the line and a tall one above it.
  - {shape: box, name: crate_2a, position_m: [0.3, -0.1], yaw_deg: -10, size_m: [0.5, 0.45, 0.4], intensity: 0.85, pattern: noise, pattern_seed: 5}
  - {shape: box, name: crate_2b, position_m: [0.5, 1.1], yaw_deg: 25, size_m: [0.3, 0.3, 0.5], intensity: 0.65, pattern: checker, pattern_scale_m: 0.05, pattern_seed: 6}
  - {shape: box, name: crate_2c, position_m: [0.1, -1.2], yaw_deg: 40, size_m: [0.35, 0.25, 0.25], intensity: 0.9, pattern: noise, pattern_seed: 7}
  # Group 3, 0.9 m before the goal: a long low box across the line, a small one beside it.
  - {shape: box, name: crate_3a, position_m: [1.6, 0.25], yaw_deg: 30, size_m: [0.3, 0.6, 0.3], intensity: 0.75, pattern: noise, pattern_seed: 8}
  - {shape: box, name: crate_3b, position_m: [1.5, -0.75], yaw_deg: 0, size_m: [0.4, 0.25, 0.25], intensity: 0.6, pattern: uniform}
robot:
  start: {x_m: -2.5, y_m: 0.0, yaw_deg: 0}
  radius_m: 0.17
  height_m: 0.46
  mass_kg: 18
  limits: {max_translate_velocity_mps: 0.4, translate_acceleration_mps2: 0.5, max_rotate_velocity_radps: 1.5, rotate_acceleration_radps2: 3.0}
camera:
  model: WAT-902A
  resolution: [320, 240]
  height_m: 0.5
  tilt_deg: 30
  forward_m: 0.1
goal: {x_m: 2.5, y_m: 0.0}
noise:
  seed: 1
  image_sigma: 2.0
  odometry: {translation_sigma_m: 0.01, rotation_sigma_rad: 0.01}
expect:
  goal_reachable: true
  goal_radius_m: 0.25
  max_collisions: 0
  max_cycles: 20
