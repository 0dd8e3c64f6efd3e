name: serpentine-24
description: Narrow scenes (issue 35) - maze-serpentine with its gaps narrowed from 70 m to 24 m
steps: 2500
seed: 1
arena: {width: 300, height: 300}
obstacles:
  - polygon: [[0, 72], [276, 72], [276, 78], [0, 78]]
  - polygon: [[24, 147], [300, 147], [300, 153], [24, 153]]
  - polygon: [[0, 222], [276, 222], [276, 228], [0, 228]]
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
