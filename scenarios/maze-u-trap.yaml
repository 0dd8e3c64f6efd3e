name: maze-u-trap
description: Beyond the paper - a U-shaped trap opening toward 12 agents, with 2 Levy targets behind its base; needs controller.agent.navigation geodesic
steps: 2500
seed: 1
arena: {width: 250, height: 250}
obstacles:
  # The cup: a base and two arms 6 m thick, open toward the swarm below.
  - polygon: [[60, 150], [190, 150], [190, 156], [60, 156]]
  - polygon: [[60, 70], [66, 70], [66, 150], [60, 150]]
  - polygon: [[184, 70], [190, 70], [190, 150], [184, 150]]
agents:
  count: 12
  region: {min: [85, 15], max: [165, 60]}
  min_spacing: 6
  v_limit: 4
  a_max: 1
targets:
  positions: [[85, 205], [165, 205]]
  motion: levy
  speed: 1.8
  clearance: 20
controller:
  name: agent
  agent:
    navigation: geodesic
