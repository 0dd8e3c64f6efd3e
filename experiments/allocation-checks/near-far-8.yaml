name: near-far-8
description: "serpentine-near-far with its three gaps narrowed to 8 m (issue 36, a scene made to break the share rule): targets 50 m and 180 m from the last gap"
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
  motion: stationary
  clearance: 20
  positions: [[266, 265], [121, 265]]   # 50 m and 179.5 m from the last gap's middle (296, 225)
controller:
  name: agent
