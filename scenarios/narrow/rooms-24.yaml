name: rooms-24
description: Narrow scenes (issue 35) - maze-rooms with its doors narrowed from 30 m to 24 m
steps: 2500
seed: 1
arena: {width: 300, height: 300}
obstacles:
  - polygon: [[147, 0], [153, 0], [153, 63], [147, 63]]
  - polygon: [[147, 87], [153, 87], [153, 213], [147, 213]]
  - polygon: [[147, 237], [153, 237], [153, 300], [147, 300]]
  - polygon: [[0, 147], [63, 147], [63, 153], [0, 153]]
  - polygon: [[87, 147], [147, 147], [147, 153], [87, 153]]
  - polygon: [[153, 147], [213, 147], [213, 153], [153, 153]]
  - polygon: [[237, 147], [300, 147], [300, 153], [237, 153]]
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
