name: open-arena
description: An open 400 m x 400 m arena without obstacles - 30 agents split over 3 Levy targets at 1.8 m/step
steps: 1000
seed: 1
arena: {width: 400, height: 400}
agents:
  count: 30
  region: {min: [150, 150], max: [250, 250]}
  min_spacing: 6
  v_limit: 4
  a_max: 1
targets:
  count: 3
  motion: levy
  speed: 1.8
  region: {min: [40, 40], max: [360, 360]}
controller:
  name: agent
