name: door-10
description: Narrow scenes (issue 35) - a 4 m wall with one door 10 m wide, 12 agents on the left, one still target 58 m behind it
steps: 1000
seed: 1
arena: {width: 200, height: 120}
obstacles:
  - polygon: [[98, 0], [102, 0], [102, 55], [98, 55]]
  - polygon: [[98, 65], [102, 65], [102, 120], [98, 120]]
agents:
  count: 12
  region: {min: [10, 20], max: [60, 100]}
  min_spacing: 6
  v_limit: 4
  a_max: 1
targets:
  positions: [[160, 60]]
  motion: stationary
controller:
  name: agent
