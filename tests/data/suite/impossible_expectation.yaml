# fbn suite's failing case (tests/robot/eval/suite_test.cc): an empty room with the goal 2 m ahead in
# plain view, whose expect block claims the goal is unreachable. A working `fbn run` reaches the
# goal and reports no "no path", so the suite must exit 1 naming this scene and "no path".
name: impossible_expectation
description: An open room whose expectations (no path to the goal) cannot be met.
room:
  size_m: [4.0, 3.0]
  floor: {texture: carpet, seed: 11}
  walls: {height_m: 1.0, thickness_m: 0.05}
robot:
  start: {x_m: -1.0, y_m: 0.0, yaw_deg: 0}
goal: {x_m: 1.0, y_m: 0.0}
expect: {goal_reachable: false, max_collisions: 0, max_cycles: 5}
