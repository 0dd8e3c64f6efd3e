name: paper-still
description: "The paper's two-target experiment with both targets still - a split that leaves a target short never breaks under the Seq decision (issue 36)"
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
  motion: stationary
  region: {min: [60, 60], max: [190, 190]}
controller:
  name: agent
