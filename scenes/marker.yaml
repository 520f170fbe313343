# A whiteboard marker lying across the robot's path: 2 cm tall, 1.5 m ahead of the start, on the
# straight line to the goal. The smallest obstacle the floor-flow analysis must see.
name: marker
description: A whiteboard marker (radius 1 cm, 12 cm long) lying across the path, 1.5 m ahead.
room:
  size_m: [6.0, 4.0]
  floor: {texture: carpet, seed: 11}
  walls: {height_m: 1.0, thickness_m: 0.05}
obstacles:
  - {shape: cylinder, name: marker, position_m: [-0.5, 0.0], yaw_deg: 90, radius_m: 0.01, length_m: 0.12, lying: true, intensity: 0.95, pattern: uniform}
robot:
  start: {x_m: -2.0, y_m: 0.0, yaw_deg: 0}
goal: {x_m: 2.0, y_m: 0.0}
expect: {goal_reachable: true, max_collisions: 0, max_cycles: 20}
