name: paper-two-targets
description: The paper's two-target experiment (section 4.2) - 12 agents, 2 Levy targets at 1.8 m/step, 250 m x 250 m with walls, 1000 steps
steps: 1000
seed: 1
arena: {width: 250, height: 250}
obstacles: []
agents:
  count: 12
  # Agents start together in one corner region, as a swarm released from a base.
  region: {min: [20, 20], max: [80, 80]}
  min_spacing: 6
  v_limit: 4      # m/step, the paper's "0 to 4 m/step"
  a_max: 1        # m/step^2
targets:
  count: 2
  motion: levy
  speed: 1.8      # m/step (section 4.2)
  region: {min: [60, 60], max: [190, 190]}
controller:
  name: agent
