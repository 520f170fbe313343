# A partition across the room with one gap of 0.45 m (1.32 × the robot's diameter), off the
# straight line: the robot must find the gap and thread it.
name: narrow_gap
description: A partition wall across the room with a single 0.45 m gap, 0.6 m off the line.
room:
  size_m: [7.0, 5.0]
  floor: {texture: carpet, seed: 111}
  walls: {height_m: 1.0, thickness_m: 0.05}
obstacles:
  # The gap spans y ∈ [0.375, 0.825] m at x = 0; the partitions reach to 2 cm from the walls.
  - {shape: box, name: partition_upper, position_m: [0.0, 1.6275], size_m: [0.2, 1.605, 0.5], intensity: 0.75}
  - {shape: box, name: partition_lower, position_m: [0.0, -1.0275], size_m: [0.2, 2.805, 0.5], intensity: 0.75}
robot:
  start: {x_m: -2.5, y_m: 0.0, yaw_deg: 0}
goal: {x_m: 2.5, y_m: 0.0}
expect: {goal_reachable: true, max_collisions: 0, max_cycles: 30}
