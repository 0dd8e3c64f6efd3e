name: cup
description: Narrow scenes (issue 35) - a cup 48 m wide and 80 m deep opening toward 12 agents, two still targets behind its base
steps: 1500
seed: 1
arena: {width: 250, height: 250}
obstacles:
  - polygon: [[95, 150], [155, 150], [155, 156], [95, 156]]
  - polygon: [[95, 70], [101, 70], [101, 150], [95, 150]]
  - polygon: [[149, 70], [155, 70], [155, 150], [149, 150]]
agents:
  count: 12
  region: {min: [90, 15], max: [160, 60]}
  min_spacing: 6
  v_limit: 4
  a_max: 1
targets:
  positions: [[105, 200], [145, 200]]
  motion: stationary
controller:
  name: agent
