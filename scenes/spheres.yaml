# Balls of several sizes, lit by a point light: curved surfaces whose normals sweep from floor-like
# at the top to wall-like at the equator.
name: spheres
description: Five spheres (radius 0.08-0.25 m) under a ceiling point light.
room:
  size_m: [7.0, 5.0]
  floor: {texture: carpet, seed: 81}
  walls: {height_m: 1.0, thickness_m: 0.05}
lights:
  - {type: ambient, intensity: 0.3}
  - {type: point, position_m: [0.0, 0.0, 2.5], intensity: 0.7}
obstacles:
  - {shape: sphere, name: ball_large, position_m: [-0.5, 0.1], radius_m: 0.25, pattern: noise, pattern_seed: 1}
  - {shape: sphere, name: ball_medium, position_m: [0.6, -0.5], radius_m: 0.15, pattern: checker, pattern_scale_m: 0.04, pattern_seed: 2}
  - {shape: sphere, name: ball_small, position_m: [1.3, 0.3], radius_m: 0.08, pattern: uniform, intensity: 0.9}
  - {shape: sphere, name: ball_left, position_m: [0.2, 1.0], radius_m: 0.2, pattern: noise, pattern_seed: 4}
  - {shape: sphere, name: ball_right, position_m: [-1.3, -0.8], radius_m: 0.12, pattern: noise, pattern_seed: 5}
robot:
  start: {x_m: -2.5, y_m: 0.0, yaw_deg: 0}
goal: {x_m: 2.5, y_m: 0.0}
expect: {goal_reachable: true, max_collisions: 0, max_cycles: 20}
