# expect: 5: room.floor.tile_size_m; 8: robot.limits.max_translate_velocity_mps; 10: noise.image_sigma; 11: expect.max_cycles
name: bad
room:
  size_m: [7.0, 5.0]
  floor: {texture: carpet, tile_size_m: 3.0}
robot:
  start: {x_m: -2.5, y_m: 0.0}
  limits: {max_translate_velocity_mps: 12.0}
goal: {x_m: 2.5, y_m: 0.0}
noise: {image_sigma: 1000}
expect: {max_cycles: 100000}
