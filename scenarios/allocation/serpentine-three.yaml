name: serpentine-three
description: "Uneven paths, made harder - the serpentine maze with 18 agents and three still targets in its top band, about 35 m, 110 m and 200 m along the path from the last gap (issue 36)"
steps: 2500
seed: 1
arena: {width: 300, height: 300}
obstacles:
  - polygon: [[0, 72], [230, 72], [230, 78], [0, 78]]
  - polygon: [[70, 147], [300, 147], [300, 153], [70, 153]]
  - polygon: [[0, 222], [230, 222], [230, 228], [0, 228]]
agents:
  count: 18
  region: {min: [20, 10], max: [130, 60]}
  min_spacing: 6
  v_limit: 4
  a_max: 1
targets:
  motion: stationary
  clearance: 20
  positions: [[255, 262], [170, 265], [60, 262]]
controller:
  name: agent
