# expect: 2: name: expected UTF-8 text; 9: obstacles[0].name: expected UTF-8 text
name: narrowÿþgap
room:
  size_m: [7.0, 5.0]
robot:
  start: {x_m: -2.5, y_m: 0.0}
goal: {x_m: 2.5, y_m: 0.0}
obstacles:
  - {shape: box, name: "cafÃ© í €", position_m: [0.0, 1.0], size_m: [0.3, 0.3, 0.3]}
