name: rooms-8
description: Narrow scenes (issue 35) - maze-rooms with its doors narrowed from 30 m to 8 m
steps: 2500
seed: 1
arena: {width: 300, height: 300}
obstacles:
  - polygon: [[147, 0], [153, 0], [153, 71], [147, 71]]
  - polygon: [[147, 79], [153, 79], [153, 221], [147, 221]]
  - polygon: [[147, 229], [153, 229], [153, 300], [147, 300]]
  - polygon: [[0, 147], [71, 147], [71, 153], [0, 153]]
  - polygon: [[79, 147], [147, 147], [147, 153], [79, 153]]
  - polygon: [[153, 147], [221, 147], [221, 153], [153, 153]]
  - polygon: [[229, 147], [300, 147], [300, 153], [229, 153]]
agents:
  count: 12
  region: {min: [15, 15], max: [110, 110]}
  min_spacing: 6
  v_limit: 4
  a_max: 1
targets:
  positions: [[195, 260], [260, 195]]
  motion: levy
  speed: 1.8
  clearance: 20
controller:
  name: agent
