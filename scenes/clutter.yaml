# Dense clutter: 18 boxes, cylinders and spheres between the start and the goal. The layout was
# drawn once with a seeded generator (Python random.seed(11), at least 0.38 m between footprints'
# bounding circles) and is written out here, so the file alone defines the scene.
name: clutter
description: 18 mixed obstacles strewn across the middle of the room, with a feasible path.
room:
  size_m: [7.0, 5.0]
  floor: {texture: carpet, seed: 41}
  walls: {height_m: 1.0, thickness_m: 0.05}
obstacles:
  - {shape: cylinder, name: cylinder_1, position_m: [1.4, 1.43], yaw_deg: 90, radius_m: 0.1, length_m: 0.46, lying: true, pattern_seed: 1}
  - {shape: sphere, name: sphere_2, position_m: [-0.04, 0.46], radius_m: 0.09, pattern_seed: 2}
  - {shape: cylinder, name: cylinder_3, position_m: [-1.28, 0.15], yaw_deg: 0, radius_m: 0.11, length_m: 0.32, lying: false, pattern_seed: 3}
  - {shape: sphere, name: sphere_4, position_m: [0.48, -1.37], radius_m: 0.18, pattern_seed: 4}
  - {shape: box, name: box_5, position_m: [-1.58, -1.24], yaw_deg: 30, size_m: [0.35, 0.39, 0.3], pattern_seed: 5}
  - {shape: sphere, name: sphere_6, position_m: [1.32, 0.08], radius_m: 0.14, pattern_seed: 6}
  - {shape: box, name: box_7, position_m: [-0.32, 1.39], yaw_deg: 75, size_m: [0.22, 0.2, 0.41], pattern_seed: 7}
  - {shape: sphere, name: sphere_8, position_m: [0.53, 1.11], radius_m: 0.12, pattern_seed: 8}
  - {shape: cylinder, name: cylinder_9, position_m: [1.15, -1.29], yaw_deg: -15, radius_m: 0.07, length_m: 0.35, lying: false, pattern_seed: 9}
  - {shape: box, name: box_10, position_m: [-0.25, -0.46], yaw_deg: 75, size_m: [0.31, 0.25, 0.28], pattern_seed: 10}
  - {shape: sphere, name: sphere_11, position_m: [-1.07, 1.8], radius_m: 0.15, pattern_seed: 11}
  - {shape: cylinder, name: cylinder_12, position_m: [0.16, 1.89], yaw_deg: 10, radius_m: 0.09, length_m: 0.47, lying: false, pattern_seed: 12}
  - {shape: sphere, name: sphere_13, position_m: [-1.38, 1.12], radius_m: 0.11, pattern_seed: 13}
  - {shape: box, name: box_14, position_m: [-0.44, -1.43], yaw_deg: -30, size_m: [0.25, 0.24, 0.47], pattern_seed: 14}
  - {shape: sphere, name: sphere_15, position_m: [1.13, -1.92], radius_m: 0.13, pattern_seed: 15}
  - {shape: sphere, name: sphere_16, position_m: [0.56, 0.09], radius_m: 0.11, pattern_seed: 16}
  - {shape: cylinder, name: cylinder_17, position_m: [-1.0, -0.38], yaw_deg: 20, radius_m: 0.1, length_m: 0.32, lying: false, pattern_seed: 17}
  - {shape: cylinder, name: cylinder_18, position_m: [0.73, -0.55], yaw_deg: -30, radius_m: 0.09, length_m: 0.25, lying: false, pattern_seed: 18}
robot:
  start: {x_m: -2.5, y_m: 0.0, yaw_deg: 0}
goal: {x_m: 2.5, y_m: 0.0}
noise: {seed: 41}
expect: {goal_reachable: true, max_collisions: 0, max_cycles: 40}
