name: serpentine-8
description: Narrow scenes (issue 35) - maze-serpentine with its gaps narrowed from 70 m to 8 m
steps: 2500
seed: 1
arena: {width: 300, height: 300}
obstacles:
  - polygon: [[0, 72], [292, 72], [292, 78], [0, 78]]
  - polygon: [[8, 147], [300, 147], [300, 153], [8, 153]]
  - polygon: [[0, 222], [292, 222], [292, 228], [0, 228]]
agents:
  count: 12
  region: {min: [20, 10], max: [130, 60]}
  min_spacing: 6
  v_limit: 4
  a_max: 1
targets:
  count: 2
  motion: levy
  speed: 1.8
  clearance: 20
  region: {min: [40, 248], max: [260, 280]}
controller:
  name: agent
