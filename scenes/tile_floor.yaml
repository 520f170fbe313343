# A tiled floor (strong regular texture, aperture problems for the flow) with a few boxes.
name: tile_floor
description: A 0.3 m tile floor with three boxes; regular texture stresses the flow's smoothness.
room:
  size_m: [7.0, 5.0]
  floor: {texture: tile, seed: 71, tile_size_m: 0.3, mean_intensity: 0.5, contrast: 0.4}
  walls: {height_m: 1.0, thickness_m: 0.05}
obstacles:
  - {shape: box, name: box_a, position_m: [-0.8, 0.5], yaw_deg: 20, size_m: [0.4, 0.4, 0.4], pattern: noise, pattern_seed: 1}
  - {shape: box, name: box_b, position_m: [0.4, -0.3], yaw_deg: -15, size_m: [0.5, 0.3, 0.3], pattern: checker, pattern_scale_m: 0.05, pattern_seed: 2}
  - {shape: box, name: box_c, position_m: [1.4, 0.6], yaw_deg: 0, size_m: [0.3, 0.3, 0.5], pattern: uniform, intensity: 0.9}
robot:
  start: {x_m: -2.5, y_m: 0.0, yaw_deg: 0}
goal: {x_m: 2.5, y_m: 0.0}
expect: {goal_reachable: true, max_collisions: 0, max_cycles: 20}
