# expect: 11: lights[1].direction
name: bad
room:
  size_m: [7.0, 5.0]
  walls: {thickness_m: 0.05}
robot:
  start: {x_m: -2.5, y_m: 0.0}
goal: {x_m: 2.5, y_m: 0.0}
lights:
  - {type: ambient, intensity: 0.3}
  - {type: directional, direction: [0.0, 0.0, 1.0], intensity: 0.7}
