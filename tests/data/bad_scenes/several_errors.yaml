# expect: 2: missing required key 'goal'; 4: room.size_m[1]; 8: robot.radius_m; 10: obstacles[0].shape; 11: obstacles[1].colour; 12: camera.tilt_deg
name: bad
room:
  size_m: [7.0, -5.0]
  walls: {thickness_m: 0.05}
robot:
  start: {x_m: -2.5, y_m: 0.0}
  radius_m: 0
obstacles:
  - {shape: cone, position_m: [0.0, 1.0], radius_m: 0.1}
  - {shape: box, position_m: [0.0, -1.0], size_m: [0.3, 0.3, 0.3], colour: red}
camera: {tilt_deg: -5}
