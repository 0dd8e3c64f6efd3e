name: maze-serpentine
description: Beyond the paper - a serpentine corridor maze (three long walls, 70 m gaps at alternate ends) between 12 agents and 2 Levy targets; needs controller.agent.navigation geodesic
steps: 2500
seed: 1
arena: {width: 300, height: 300}
obstacles:
  # Three walls 6 m thick, open at alternate ends: the way from the bottom
  # band to the top one runs right, left, right.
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
  count: 2
  motion: levy
  speed: 1.8
  # Far enough from the walls that a ring of 16 m fits around a target.
  clearance: 20
  region: {min: [40, 248], max: [260, 280]}
controller:
  name: agent
  agent:
    navigation: geodesic
