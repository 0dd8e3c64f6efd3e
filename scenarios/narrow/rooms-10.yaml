name: rooms-10
description: Narrow scenes (issue 35) - maze-rooms with its doors narrowed from 30 m to 10 m
steps: 2500
seed: 1
arena: {width: 300, height: 300}
obstacles:
  - polygon: [[147, 0], [153, 0], [153, 70], [147, 70]]
  - polygon: [[147, 80], [153, 80], [153, 220], [147, 220]]
  - polygon: [[147, 230], [153, 230], [153, 300], [147, 300]]
  - polygon: [[0, 147], [70, 147], [70, 153], [0, 153]]
  - polygon: [[80, 147], [147, 147], [147, 153], [80, 153]]
  - polygon: [[153, 147], [220, 147], [220, 153], [153, 153]]
  - polygon: [[230, 147], [300, 147], [300, 153], [230, 153]]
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
