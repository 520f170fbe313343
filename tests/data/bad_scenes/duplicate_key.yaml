# expect: 8: duplicate key 'goal'
name: bad
room:
  size_m: [7.0, 5.0]
robot:
  start: {x_m: -2.5, y_m: 0.0}
goal: {x_m: 2.5, y_m: 0.0}
goal: {x_m: 2.0, y_m: 0.0}
