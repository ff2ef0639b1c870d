# The built-in object kinds (capermoma_bt.sim.catalog reads this file once, into CATALOG, in this order;
# the order is the learned detector's class order). YCB sizes/masses: 006_mustard_bottle 95 x 58 x 190 mm,
# 0.603 kg; 025_mug 117 x 81 x 81 mm (with handle), 0.118 kg. The everyday kinds after the YCB object set
# (Calli et al., "Benchmarking in manipulation research: the YCB object and model set", IEEE RAM 22(3),
# 2015, Table I: outer dimensions and masses) are our own primitives or composites of parts (no meshes);
# their friction coefficients are modelling assumptions by material (YCB gives none), see the table in
# docs/simulator.md.
#
# A kind: its shape (sphere, box, cylinder or composite), dims (sphere [r], box [x, y, z], cylinder
# [r, h]) or parts, mass (kg), friction, rolling_friction and spinning_friction (defaults 0.8, 0.0,
# 0.001), rgba (a palette name or [r, g, b, a]); its label is its name. A part: shape, dims, offset
# (from the composite's centre, m) and rgba (the kind's when left out), or {make: NAME, ...}: the
# parts a generator of capermoma_bt.sim.catalog makes from the arguments given (banana, bowl, c_handle).

# colours by name
palette:
  red: [0.85, 0.1, 0.1, 1.0]
  yellow: [0.95, 0.8, 0.08, 1.0]
  dark_blue: [0.1, 0.15, 0.55, 1.0]
  banana_yellow: [0.93, 0.82, 0.22, 1.0]
  banana_tip: [0.35, 0.26, 0.1, 1.0]
  soup_red: [0.72, 0.08, 0.08, 1.0]
  can_white: [0.9, 0.88, 0.84, 1.0]
  cracker_red: [0.8, 0.2, 0.1, 1.0]
  sugar_white: [0.93, 0.92, 0.86, 1.0]
  tin_silver: [0.7, 0.72, 0.75, 1.0]
  tuna_blue: [0.2, 0.35, 0.7, 1.0]
  pitcher_blue: [0.2, 0.45, 0.78, 1.0]
  mug_red: [0.78, 0.14, 0.14, 1.0]
  marker_black: [0.08, 0.08, 0.09, 1.0]
  marker_grey: [0.75, 0.75, 0.78, 1.0]
  meat_blue: [0.15, 0.25, 0.6, 1.0]
  gelatin_red: [0.86, 0.3, 0.35, 1.0]
  pudding_brown: [0.45, 0.28, 0.15, 1.0]
  chef_blue: [0.12, 0.3, 0.65, 1.0]
  tennis_yellow: [0.82, 0.92, 0.2, 1.0]
  foam_red: [0.85, 0.25, 0.2, 1.0]
  wood: [0.8, 0.65, 0.45, 1.0]
  chips_red: [0.75, 0.15, 0.1, 1.0]
  plate_white: [0.95, 0.94, 0.92, 1.0]
  bleach_white: [0.94, 0.94, 0.96, 1.0]
  bleach_cap: [0.85, 0.55, 0.1, 1.0]

kinds:
  apple:
    shape: sphere
    dims: [0.0375]
    mass: 0.15
    friction: 0.9
    rolling_friction: 0.0005
    spinning_friction: 0.002
    rgba: red
  mustard_bottle:
    shape: composite
    parts:
      - {shape: box, dims: [0.058, 0.095, 0.15], offset: [0.0, 0.0, 0.075]}
      - {shape: cylinder, dims: [0.017, 0.04], offset: [0.0, 0.012, 0.17]}
    mass: 0.603
    friction: 0.9
    rgba: yellow
  coffee_cup:
    shape: composite
    parts:
      - {shape: cylinder, dims: [0.0405, 0.081], offset: [0.0, 0.0, 0.0405]}
      - {shape: box, dims: [0.036, 0.012, 0.05], offset: [0.058, 0.0, 0.042]}
    mass: 0.118
    friction: 0.9
    rgba: dark_blue
  green_box:
    shape: box
    dims: [0.06, 0.16, 0.21]
    mass: 0.41
    rgba: [0.15, 0.6, 0.2, 1.0]
  white_cup:
    shape: cylinder
    dims: [0.035, 0.09]
    mass: 0.08
    rgba: [0.95, 0.95, 0.95, 1.0]
  grey_can:
    shape: cylinder
    dims: [0.033, 0.12]
    mass: 0.35
    rgba: [0.55, 0.56, 0.6, 1.0]
  orange_box:
    shape: box
    dims: [0.07, 0.07, 0.1]
    mass: 0.2
    rgba: [0.8, 0.45, 0.15, 1.0]
  green_ball:
    shape: sphere
    dims: [0.035]
    mass: 0.06
    friction: 0.9
    rolling_friction: 0.0005
    spinning_friction: 0.002
    rgba: [0.3, 0.75, 0.25, 1.0]
  white_bowl:
    shape: cylinder
    dims: [0.07, 0.05]
    mass: 0.15
    rgba: [0.92, 0.92, 0.88, 1.0]
  red_block:
    shape: box
    dims: [0.06, 0.06, 0.06]
    mass: 0.1
    rgba: red
  # --- everyday kinds after YCB (number, Table I size, mass) ---
  # 011 banana, 36 x 190 mm, 66 g: a curved row of discs lying flat; grasped across its middle
  banana:
    shape: composite
    parts:
      - {make: banana, tip_rgba: banana_tip}
    mass: 0.066
    friction: 0.7
    spinning_friction: 0.002
    rgba: banana_yellow
  # 024 bowl, d 159 x 53 mm, 147 g: an open bowl (foot + 12 rods); too wide to hold across, the rim is pinched
  bowl:
    shape: composite
    parts:
      - {make: bowl}
    mass: 0.147
    friction: 0.6
    rgba: [0.85, 0.2, 0.15, 1.0]
  # 005 tomato soup can, d 66 x 101 mm, 349 g: red top half, white bottom half
  tomato_soup_can:
    shape: composite
    parts:
      - {shape: cylinder, dims: [0.033, 0.0505], offset: [0.0, 0.0, 0.02525], rgba: can_white}
      - {shape: cylinder, dims: [0.033, 0.0505], offset: [0.0, 0.0, 0.07575], rgba: soup_red}
    mass: 0.349
    friction: 0.5
    rgba: soup_red
  # 003 cracker box, 60 x 158 x 210 mm, 411 g: held across its 60 mm side
  cracker_box:
    shape: box
    dims: [0.06, 0.158, 0.21]
    mass: 0.411
    friction: 0.6
    rgba: cracker_red
  # 004 sugar box, 38 x 89 x 175 mm, 514 g
  sugar_box:
    shape: box
    dims: [0.038, 0.089, 0.175]
    mass: 0.514
    friction: 0.6
    rgba: sugar_white
  # 007 tuna fish can, d 85 x 33 mm, 171 g: low and wide, held from above across its diameter
  tuna_can:
    shape: composite
    parts:
      - {shape: cylinder, dims: [0.0425, 0.027], offset: [0.0, 0.0, 0.0135], rgba: tuna_blue}
      - {shape: cylinder, dims: [0.0425, 0.006], offset: [0.0, 0.0, 0.03], rgba: tin_silver}
    mass: 0.171
    friction: 0.5
    rgba: tuna_blue
  # 019 pitcher base, d 108 x 235 mm, 178 g: a plastic jug with a C handle; held around its body
  pitcher:
    shape: composite
    parts:
      - {shape: cylinder, dims: [0.054, 0.235], offset: [0.0, 0.0, 0.1175]}
      - {make: c_handle, x0: 0.054, z_lo: 0.07, z_hi: 0.20, reach: 0.04, bar: 0.012, width: 0.02}
    mass: 0.178
    friction: 0.6
    rgba: pitcher_blue
  # 025 mug, d 80 x 82 mm, 118 g (red, as the YCB mug is), with an open C handle
  mug:
    shape: composite
    parts:
      - {shape: cylinder, dims: [0.04, 0.082], offset: [0.0, 0.0, 0.041]}
      - {make: c_handle, x0: 0.040, z_lo: 0.015, z_hi: 0.070, reach: 0.026, bar: 0.008, width: 0.012}
    mass: 0.118
    friction: 0.7
    rgba: mug_red
  # 040 large marker, d 18 x 121 mm, 15.8 g: lying flat (a square rod with a grey cap), held from above
  marker:
    shape: composite
    parts:
      - {shape: box, dims: [0.1, 0.018, 0.018], offset: [-0.0105, 0.0, 0.009]}
      - {shape: box, dims: [0.021, 0.019, 0.019], offset: [0.05, 0.0, 0.0095], rgba: marker_grey}
    mass: 0.0158
    friction: 0.6
    rgba: marker_black
  # 010 potted meat can, 50 x 97 x 82 mm, 370 g
  potted_meat_can:
    shape: box
    dims: [0.05, 0.097, 0.082]
    mass: 0.37
    friction: 0.5
    rgba: meat_blue
  # 009 gelatin box, 28 x 85 x 73 mm, 97 g
  gelatin_box:
    shape: box
    dims: [0.028, 0.085, 0.073]
    mass: 0.097
    friction: 0.6
    rgba: gelatin_red
  # 008 pudding box, 35 x 110 x 89 mm, 187 g
  pudding_box:
    shape: box
    dims: [0.035, 0.11, 0.089]
    mass: 0.187
    friction: 0.6
    rgba: pudding_brown
  # 002 master chef (coffee) can, d 102 x 139 mm, 414 g
  master_chef_can:
    shape: cylinder
    dims: [0.051, 0.139]
    mass: 0.414
    friction: 0.5
    rgba: chef_blue
  # 001 chips can, d 75 x 250 mm, 205 g
  chips_can:
    shape: cylinder
    dims: [0.0375, 0.25]
    mass: 0.205
    friction: 0.6
    rgba: chips_red
  # 056 tennis ball, d 64.7 mm, 58 g: felt (high friction), rolls
  tennis_ball:
    shape: sphere
    dims: [0.03235]
    mass: 0.058
    friction: 0.9
    rolling_friction: 0.001
    spinning_friction: 0.002
    rgba: tennis_yellow
  # 061 foam brick, 50 x 75 x 50 mm, 28 g
  foam_brick:
    shape: box
    dims: [0.05, 0.075, 0.05]
    mass: 0.028
    friction: 0.9
    rgba: foam_red
  # 036 wood block, 85 x 85 x 200 mm, 729 g
  wood_block:
    shape: box
    dims: [0.085, 0.085, 0.2]
    mass: 0.729
    friction: 0.6
    rgba: wood
  # 021 bleach cleanser, 250 x 98 x 65 mm, 1131 g (near the HSR's 1.2 kg payload): held across 65 mm
  bleach_cleanser:
    shape: composite
    parts:
      - {shape: box, dims: [0.065, 0.098, 0.225], offset: [0.0, 0.0, 0.1125]}
      - {shape: cylinder, dims: [0.016, 0.025], offset: [0.0, 0.025, 0.2375], rgba: bleach_cap}
    mass: 1.131
    friction: 0.6
    rgba: bleach_white
  # 029 plate, d 258 x 24 mm, 279 g: NOT graspable by the HSR's hand (wider than the 135 mm opening
  # and too thin to hold at its edge from above or from the side); a distractor or a support only
  plate:
    shape: cylinder
    dims: [0.129, 0.024]
    mass: 0.279
    friction: 0.5
    rgba: plate_white

# Kinds the HSR's hand cannot pick up (kind: why); every other kind has a scripted grasp in
# tests/sim/test_catalog_grasps.py. A world may still name them as objects (distractors, decoys).
ungraspable:
  plate: "258 mm across (the hand opens 135 mm) and 24 mm thin: no finger reaches under its edge"
  white_bowl: "a solid disc 140 mm across and 50 mm high: wider than the 135 mm opening, no rim to pinch"
