# A corridor 0.442 m wide (1.3 × the robot's 0.34 m diameter), 2.6 m long, made of long boxes and
# sealed to the room's walls by two partitions: the only way to the goal is through it.
name: corridor
description: A 0.442 m wide, 2.6 m long corridor of boxes leads to the goal.
room:
  size_m: [7.0, 5.0]
  floor: {texture: carpet, seed: 31}
  walls: {height_m: 1.0, thickness_m: 0.05}
obstacles:
  # Corridor walls: inner faces at y = ±0.221 m, x from -1.0 to 1.6 m.
  - {shape: box, name: corridor_left, position_m: [0.3, 0.271], size_m: [2.6, 0.1, 0.4], intensity: 0.8}
  - {shape: box, name: corridor_right, position_m: [0.3, -0.271], size_m: [2.6, 0.1, 0.4], intensity: 0.8}
  # Partitions at the corridor's mouth, reaching to 2.9 cm from the room's walls.
  - {shape: box, name: partition_left, position_m: [-0.95, 1.321], size_m: [0.1, 2.2, 0.4], intensity: 0.7}
  - {shape: box, name: partition_right, position_m: [-0.95, -1.321], size_m: [0.1, 2.2, 0.4], intensity: 0.7}
robot:
  start: {x_m: -2.5, y_m: 0.0, yaw_deg: 0}
goal: {x_m: 2.5, y_m: 0.0}
expect: {goal_reachable: true, max_collisions: 0, max_cycles: 30}
