# No walls: a floor patch that ends at its edge, so the far image rows show no wall. Tests that
# nothing assumes a wall behind the obstacles.
name: open_floor
description: An 8 x 8 m open floor without walls and three boxes.
room:
  size_m: [8.0, 8.0]
  floor: {texture: carpet, seed: 101}
obstacles:
  - {shape: box, name: box_a, position_m: [-0.5, 0.4], yaw_deg: 10, size_m: [0.4, 0.4, 0.4]}
  - {shape: box, name: box_b, position_m: [0.6, -0.3], yaw_deg: -25, size_m: [0.5, 0.35, 0.3]}
  - {shape: cylinder, name: post, position_m: [1.5, 0.5], radius_m: 0.12, length_m: 0.5}
robot:
  start: {x_m: -2.5, y_m: 0.0, yaw_deg: 0}
goal: {x_m: 2.5, y_m: 0.0}
expect: {goal_reachable: true, max_collisions: 0, max_cycles: 20}
