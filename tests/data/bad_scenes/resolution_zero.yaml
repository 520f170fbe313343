# expect: 10: camera.resolution[1]
name: bad
room:
  size_m: [7.0, 5.0]
  walls: {thickness_m: 0.05}
robot:
  start: {x_m: -2.5, y_m: 0.0}
goal: {x_m: 2.5, y_m: 0.0}
camera:
  resolution: [320, 0]
