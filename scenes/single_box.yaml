# One box in the middle of the straight line: the simplest detour.
name: single_box
description: A single 0.5 m cube on the straight line between start and goal.
room:
  size_m: [7.0, 5.0]
  floor: {texture: carpet, seed: 61}
  walls: {height_m: 1.0, thickness_m: 0.05}
obstacles:
  - {shape: box, name: cube, position_m: [0.0, 0.0], yaw_deg: 0, size_m: [0.5, 0.5, 0.5], intensity: 0.8, pattern: noise, pattern_seed: 1}
robot:
  start: {x_m: -2.5, y_m: 0.0, yaw_deg: 0}
goal: {x_m: 2.5, y_m: 0.0}
expect: {goal_reachable: true, max_collisions: 0, max_cycles: 15}
