name: rooms-15
description: Narrow scenes (issue 35) - maze-rooms with its doors narrowed from 30 m to 15 m
steps: 2500
seed: 1
arena: {width: 300, height: 300}
obstacles:
  - polygon: [[147, 0], [153, 0], [153, 67.5], [147, 67.5]]
  - polygon: [[147, 82.5], [153, 82.5], [153, 217.5], [147, 217.5]]
  - polygon: [[147, 232.5], [153, 232.5], [153, 300], [147, 300]]
  - polygon: [[0, 147], [67.5, 147], [67.5, 153], [0, 153]]
  - polygon: [[82.5, 147], [147, 147], [147, 153], [82.5, 153]]
  - polygon: [[153, 147], [217.5, 147], [217.5, 153], [153, 153]]
  - polygon: [[232.5, 147], [300, 147], [300, 153], [232.5, 153]]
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
