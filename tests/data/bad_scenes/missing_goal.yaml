# expect: 2: missing required key 'goal'
name: bad
room:
  size_m: [7.0, 5.0]
robot:
  start: {x_m: -2.5, y_m: 0.0}
