# The room of paper_room with nothing in it: every nav stage's null case (all floor, no obstacle).
name: empty_room
description: The paper's 7 x 5 m room without obstacles.
room:
  size_m: [7.0, 5.0]
  floor: {texture: carpet, seed: 7}
  walls: {height_m: 1.0, thickness_m: 0.05, intensity: 0.75}
robot:
  start: {x_m: -2.5, y_m: 0.0, yaw_deg: 0}
goal: {x_m: 2.5, y_m: 0.0}
expect: {goal_reachable: true, max_collisions: 0, max_cycles: 10}
