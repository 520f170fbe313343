# expect: 10: lights[1].type
name: bad
room:
  size_m: [7.0, 5.0]
robot:
  start: {x_m: -2.5, y_m: 0.0}
goal: {x_m: 2.5, y_m: 0.0}
lights:
  - {type: ambient, intensity: 0.4}
  - {intensity: 0.6, direction: [0.3, 0.2, -1.0]}
