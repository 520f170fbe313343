# expect: 10: obstacles[0].shape
name: bad
room:
  size_m: [7.0, 5.0]
  walls: {thickness_m: 0.05}
robot:
  start: {x_m: -2.5, y_m: 0.0}
goal: {x_m: 2.5, y_m: 0.0}
obstacles:
  - {position_m: [0.0, 1.0], size_m: [0.3, 0.3, 0.3]}
