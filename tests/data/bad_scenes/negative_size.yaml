# expect: 11: obstacles[1].size_m[1]
name: bad
room:
  size_m: [7.0, 5.0]
  walls: {thickness_m: 0.05}
robot:
  start: {x_m: -2.5, y_m: 0.0}
goal: {x_m: 2.5, y_m: 0.0}
obstacles:
  - {shape: box, name: crate, position_m: [1.5, 0.2], yaw_deg: 15, size_m: [0.4, 0.3, 0.35]}
  - {shape: box, name: crate_2, position_m: [0.0, 1.0], size_m: [0.4, -0.3, 0.35]}
