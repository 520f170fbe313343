# Upright posts and lying pipes: round walls and low horizontal obstacles.
name: cylinders
description: Three upright cylinders and two lying ones across the room.
room:
  size_m: [7.0, 5.0]
  floor: {texture: carpet, seed: 91}
  walls: {height_m: 1.0, thickness_m: 0.05}
obstacles:
  - {shape: cylinder, name: post_a, position_m: [-1.0, 0.3], radius_m: 0.1, length_m: 0.6, lying: false, pattern: noise, pattern_seed: 1}
  - {shape: cylinder, name: post_b, position_m: [0.2, -0.4], radius_m: 0.15, length_m: 0.4, lying: false, pattern: checker, pattern_scale_m: 0.04, pattern_seed: 2}
  - {shape: cylinder, name: post_c, position_m: [1.2, 0.8], radius_m: 0.05, length_m: 0.8, lying: false, pattern: uniform, intensity: 0.9}
  - {shape: cylinder, name: pipe_a, position_m: [0.5, 0.9], yaw_deg: 60, radius_m: 0.06, length_m: 0.8, lying: true, pattern: noise, pattern_seed: 4}
  - {shape: cylinder, name: pipe_b, position_m: [1.5, -0.6], yaw_deg: -30, radius_m: 0.08, length_m: 0.6, lying: true, pattern: noise, pattern_seed: 5}
robot:
  start: {x_m: -2.5, y_m: 0.0, yaw_deg: 0}
goal: {x_m: 2.5, y_m: 0.0}
expect: {goal_reachable: true, max_collisions: 0, max_cycles: 20}
