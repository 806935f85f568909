# Static (Coulomb) friction coefficients mu between contact materials; symmetric, mu(a, b) = mu(b, a).
#
# Source: GraspIt!'s default static friction table (A. T. Miller's simulator, the one of
# Miller & Allen, ICRA 1999; GraspIt's material table `Cof`/`cofTable`, materials glass, metal,
# plastic, wood, rubber, stone plus frictionless), as gathered in
# the project's reference notes. Numbers are facts; this file is our own.
# The paper: rubber-plastic contacts get large cones (1.0), metal-plastic small ones (0.2).
#
# Format: static_friction: {material: {other_material: mu}}. List each pair once, in either
# order (a pair given in both orders must agree). Every pair of the materials named here must
# have a value (the file is checked when loaded). mu >= 0; mu = 0 is a frictionless contact
# (it transmits only its normal force). Add a material by adding its row and its pairs here.
static_friction:
  glass:   {glass: 0.2, metal: 0.2, plastic: 0.2, wood: 0.3, rubber: 1.0, stone: 0.3}
  metal:   {metal: 0.2, plastic: 0.2, wood: 0.3, rubber: 1.0, stone: 0.4}
  plastic: {plastic: 0.3, wood: 0.4, rubber: 1.0, stone: 0.4}
  wood:    {wood: 0.4, rubber: 1.0, stone: 0.6}
  rubber:  {rubber: 2.0, stone: 1.5}
  stone:   {stone: 0.7}
  frictionless:
    {frictionless: 0.0, glass: 0.0, metal: 0.0, plastic: 0.0, wood: 0.0, rubber: 0.0, stone: 0.0}
