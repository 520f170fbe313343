# expect: 3: room: expected a map
name: bad
room: 7.0
robot:
  start: {x_m: -2.5, y_m: 0.0}
goal: {x_m: 2.5, y_m: 0.0}
