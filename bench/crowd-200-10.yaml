# The crowd scene of issue 40 (entrap_bench --busy, docs/journal/performance.md): 200 agents, 10 Levy targets.
name: crowd-200-10
steps: 1000
seed: 1
arena: {width: 500, height: 500}
agents:
  count: 200
  region: {min: [20, 20], max: [200, 200]}
  min_spacing: 6
  v_limit: 4
  a_max: 1
targets:
  count: 10
  motion: levy
  speed: 1.8
  region: {min: [100, 100], max: [400, 400]}
controller:
  name: agent
