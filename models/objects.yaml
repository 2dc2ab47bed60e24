# The package's own object catalogue: the twenty built-in objects, entries of the same
# format as a user's catalogue file (docs/objects.md; read by haptic_drake.catalog with
# pydrake's yaml_load_typed). Each is a model taken as it is: the SDFormat file that
# `haptic-drake models` generates to exactly this size and mass
# (haptic_drake/assets/ycb), relative to this file. Sources of every mass and size, and
# where each object stands: the docstring of haptic_drake/catalog.py. Their approaches
# are the scene config's (haptic_drake/config.py, _default_approaches).
objects:
# The paper's five, in the paper's order o1..o5 (the paper5 set).
- {id: 007_tuna_fish_can, alias: tuna_can, mass: 0.171, size: [0.084, 0.084, 0.0335],
   model: ycb/007_tuna_fish_can/007_tuna_fish_can.sdf}
- {id: 025_mug, alias: mug, mass: 0.118, size: [0.117, 0.093, 0.0813],
   model: ycb/025_mug/025_mug.sdf}
- {id: 024_bowl, alias: bowl, mass: 0.147, size: [0.1628, 0.1628, 0.055],
   model: ycb/024_bowl/024_bowl.sdf}
- {id: 055_baseball, alias: baseball, mass: 0.148, size: [0.0732, 0.0732, 0.0732],
   model: ycb/055_baseball/055_baseball.sdf}
- {id: 061_foam_brick, alias: foam_brick, mass: 0.028, size: [0.05, 0.05, 0.075],
   model: ycb/061_foam_brick/061_foam_brick.sdf}
# Balls (spheres).
- {id: 058_golf_ball, alias: golf_ball, mass: 0.046, size: [0.0426, 0.0426, 0.0426],
   model: ycb/058_golf_ball/058_golf_ball.sdf}
- {id: 057_racquetball, alias: racquetball, mass: 0.041, size: [0.0558, 0.0558, 0.0558],
   model: ycb/057_racquetball/057_racquetball.sdf}
- {id: 056_tennis_ball, alias: tennis_ball, mass: 0.058, size: [0.0668, 0.0668, 0.0668],
   model: ycb/056_tennis_ball/056_tennis_ball.sdf}
- {id: 054_softball, alias: softball, mass: 0.191, size: [0.0954, 0.0954, 0.0954],
   model: ycb/054_softball/054_softball.sdf}
- {id: 017_orange, alias: orange, mass: 0.047, size: [0.0725, 0.0725, 0.0725],
   model: ycb/017_orange/017_orange.sdf}
# Cans (cylinders; the potted meat can is a rectangular can, a box).
- {id: 005_tomato_soup_can, alias: tomato_soup_can, mass: 0.349, size: [0.066, 0.066, 0.101],
   model: ycb/005_tomato_soup_can/005_tomato_soup_can.sdf}
- {id: 002_master_chef_can, alias: master_chef_can, mass: 0.414, size: [0.102, 0.102, 0.139],
   model: ycb/002_master_chef_can/002_master_chef_can.sdf}
- {id: 010_potted_meat_can, alias: potted_meat_can, mass: 0.37, size: [0.0966, 0.0526, 0.0785],
   model: ycb/010_potted_meat_can/010_potted_meat_can.sdf}
# Boxes.
- {id: 009_gelatin_box, alias: gelatin_box, mass: 0.097, size: [0.085, 0.073, 0.028],
   model: ycb/009_gelatin_box/009_gelatin_box.sdf}
- {id: 008_pudding_box, alias: pudding_box, mass: 0.187, size: [0.11, 0.089, 0.035],
   model: ycb/008_pudding_box/008_pudding_box.sdf}
- {id: 004_sugar_box, alias: sugar_box, mass: 0.514, size: [0.175, 0.089, 0.038],
   model: ycb/004_sugar_box/004_sugar_box.sdf}
- {id: 077_rubiks_cube, alias: rubiks_cube, mass: 0.094, size: [0.058, 0.058, 0.058],
   model: ycb/077_rubiks_cube/077_rubiks_cube.sdf}
- {id: 036_wood_block, alias: wood_block, mass: 0.729, size: [0.085, 0.085, 0.2],
   model: ycb/036_wood_block/036_wood_block.sdf}
# Stacking cups (open cups of revolution): the smallest and the largest.
- {id: 065-a_cups, alias: cup_a, mass: 0.013, size: [0.0573, 0.0573, 0.0615],
   model: ycb/065-a_cups/065-a_cups.sdf}
- {id: 065-j_cups, alias: cup_j, mass: 0.038, size: [0.1027, 0.1027, 0.0755],
   model: ycb/065-j_cups/065-j_cups.sdf}
sets:
  # The default everywhere: the committed databases hold exactly these.
  paper5: [007_tuna_fish_can, 025_mug, 024_bowl, 055_baseball, 061_foam_brick]
  # The whole catalogue.
  ycb20: [007_tuna_fish_can, 025_mug, 024_bowl, 055_baseball, 061_foam_brick,
          058_golf_ball, 057_racquetball, 056_tennis_ball, 054_softball, 017_orange,
          005_tomato_soup_can, 002_master_chef_can, 010_potted_meat_can, 009_gelatin_box, 008_pudding_box,
          004_sugar_box, 077_rubiks_cube, 036_wood_block, 065-a_cups, 065-j_cups]
