name: maze-rooms
description: Beyond the paper - four rooms joined by 30 m doors; 12 agents start in one room, 2 Levy targets in the room across (two doors away); needs controller.agent.navigation geodesic
steps: 2500
seed: 1
arena: {width: 300, height: 300}
obstacles:
  # A cross of walls 6 m thick, each arm with one door 30 m wide.
  - polygon: [[147, 0], [153, 0], [153, 60], [147, 60]]
  - polygon: [[147, 90], [153, 90], [153, 210], [147, 210]]
  - polygon: [[147, 240], [153, 240], [153, 300], [147, 300]]
  - polygon: [[0, 147], [60, 147], [60, 153], [0, 153]]
  - polygon: [[90, 147], [147, 147], [147, 153], [90, 153]]
  - polygon: [[153, 147], [210, 147], [210, 153], [153, 153]]
  - polygon: [[240, 147], [300, 147], [300, 153], [240, 153]]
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
  agent:
    navigation: geodesic
