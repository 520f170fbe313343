# expect: 12: noise.odometry.translation_sigma_m
name: bad
room:
  size_m: [7.0, 5.0]
  walls: {thickness_m: 0.05}
robot:
  start: {x_m: -2.5, y_m: 0.0}
goal: {x_m: 2.5, y_m: 0.0}
noise:
  seed: 3
  image_sigma: 2.0
  odometry: {translation_sigma_m: -0.01, rotation_sigma_rad: 0.01}
