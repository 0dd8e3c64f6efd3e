name: serpentine-near-far
description: Uneven paths - the serpentine maze with two still targets in its top band, one 50 m and one 180 m from the last gap; every target needs its six agents (issue 36)
steps: 2500
seed: 1
arena: {width: 300, height: 300}
obstacles:
  - polygon: [[0, 72], [230, 72], [230, 78], [0, 78]]
  - polygon: [[70, 147], [300, 147], [300, 153], [70, 153]]
  - polygon: [[0, 222], [230, 222], [230, 228], [0, 228]]
agents:
  count: 12
  region: {min: [20, 10], max: [130, 60]}
  min_spacing: 6
  v_limit: 4
  a_max: 1
targets:
  motion: stationary
  clearance: 20
  positions: [[235, 265], [90, 265]]   # 50 m and 179.5 m in a straight line from the last gap's middle (265, 225)
controller:
  name: agent
