# The goal stands inside a ring of eight boxes (radius 0.6 m); the gaps between them (at most
# 0.12 m) are narrower than the robot (0.34 m). The run must end reporting that there is no path.
# A sound "no path" needs the ring seen from every side (unseen floor counts as passable), so the
# robot has to drive round it: 14 to 35 cycles on noise seeds 1-8, 20 on its own (docs/suite.md).
name: unreachable
description: The goal is enclosed by a ring of eight boxes; no path exists.
room:
  size_m: [7.0, 5.0]
  floor: {texture: carpet, seed: 51}
  walls: {height_m: 1.0, thickness_m: 0.05}
obstacles:
  - {shape: box, name: ring_1, position_m: [2.600, 0.000], yaw_deg: 90, size_m: [0.42, 0.12, 0.4], pattern_seed: 1}
  - {shape: box, name: ring_2, position_m: [2.424, 0.424], yaw_deg: 135, size_m: [0.42, 0.12, 0.4], pattern_seed: 2}
  - {shape: box, name: ring_3, position_m: [2.000, 0.600], yaw_deg: 0, size_m: [0.42, 0.12, 0.4], pattern_seed: 3}
  - {shape: box, name: ring_4, position_m: [1.576, 0.424], yaw_deg: 45, size_m: [0.42, 0.12, 0.4], pattern_seed: 4}
  - {shape: box, name: ring_5, position_m: [1.400, 0.000], yaw_deg: 90, size_m: [0.42, 0.12, 0.4], pattern_seed: 5}
  - {shape: box, name: ring_6, position_m: [1.576, -0.424], yaw_deg: 135, size_m: [0.42, 0.12, 0.4], pattern_seed: 6}
  - {shape: box, name: ring_7, position_m: [2.000, -0.600], yaw_deg: 0, size_m: [0.42, 0.12, 0.4], pattern_seed: 7}
  - {shape: box, name: ring_8, position_m: [2.424, -0.424], yaw_deg: 45, size_m: [0.42, 0.12, 0.4], pattern_seed: 8}
robot:
  start: {x_m: -2.5, y_m: 0.0, yaw_deg: 0}
goal: {x_m: 2.0, y_m: 0.0}
expect: {goal_reachable: false, max_collisions: 0, max_cycles: 40}
