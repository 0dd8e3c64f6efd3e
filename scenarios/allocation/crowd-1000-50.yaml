name: crowd-1000-50
description: "A large crowd - 1000 agents and 50 Levy targets, bench/crowd-200-10.yaml scaled by sqrt 5 (1118 m arena): every target needs its even share of 20 (issue 36)"
steps: 1000
seed: 1
arena: {width: 1118, height: 1118}
agents:
  count: 1000
  region: {min: [20, 20], max: [447, 447]}
  min_spacing: 6
  v_limit: 4
  a_max: 1
targets:
  count: 50
  motion: levy
  speed: 1.8
  region: {min: [224, 224], max: [894, 894]}
controller:
  name: agent
