# A U-shaped trap of three boxes around the straight line to the goal, its opening towards the
# robot: a potential-field planner falls into its local minimum; a good planner goes around.
name: u_trap
description: Three boxes form a U (1.2 m wide, 1.15 m deep) opening towards the robot.
room:
  size_m: [7.0, 5.0]
  floor: {texture: carpet, seed: 21}
  walls: {height_m: 1.0, thickness_m: 0.05}
obstacles:
  - {shape: box, name: u_back, position_m: [0.6, 0.0], size_m: [0.1, 1.4, 0.4], intensity: 0.8}
  - {shape: box, name: u_left_arm, position_m: [0.0, 0.65], size_m: [1.1, 0.1, 0.4], intensity: 0.7}
  - {shape: box, name: u_right_arm, position_m: [0.0, -0.65], size_m: [1.1, 0.1, 0.4], intensity: 0.7}
robot:
  start: {x_m: -2.5, y_m: 0.0, yaw_deg: 0}
goal: {x_m: 2.5, y_m: 0.0}
expect: {goal_reachable: true, max_collisions: 0, max_cycles: 30}
