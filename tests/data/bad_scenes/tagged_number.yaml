# expect: 6: robot.start.x_m; 7: goal.x_m
name: bad
room:
  size_m: [7.0, 5.0]
robot:
  start: {x_m: !!seq -2.5, y_m: 0.0}
goal: {x_m: !<?> 2.5, y_m: 0.0}
