# expect: 4: room.size_m[0]
name: bad
room:
  size_m: [20.5, 5.0]
robot:
  start: {x_m: -2.5, y_m: 0.0}
goal: {x_m: 2.5, y_m: 0.0}
