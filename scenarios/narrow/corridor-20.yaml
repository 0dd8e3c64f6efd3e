name: corridor-20
description: Narrow scenes (issue 35) - a corridor 40 m long and 20 m wide, 12 agents on the left, one still target 60 m behind it
steps: 1000
seed: 1
arena: {width: 240, height: 120}
obstacles:
  - polygon: [[100, 0], [140, 0], [140, 50], [100, 50]]
  - polygon: [[100, 70], [140, 70], [140, 120], [100, 120]]
agents:
  count: 12
  region: {min: [10, 20], max: [60, 100]}
  min_spacing: 6
  v_limit: 4
  a_max: 1
targets:
  positions: [[200, 60]]
  motion: stationary
controller:
  name: agent
