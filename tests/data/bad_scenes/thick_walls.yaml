# expect: 5: room.walls.thickness_m
name: bad
room:
  size_m: [7.0, 5.0]
  walls: {height_m: 1.0, thickness_m: 2.5}
robot:
  start: {x_m: -2.5, y_m: 0.0}
goal: {x_m: 2.5, y_m: 0.0}
