# A lone agent, a wall straight ahead and its target behind it (direct
# navigation): where does it stop? Run by experiments/stop_radius.sh.
name: wall-ahead
steps: 300
arena: {width: 200, height: 120}
obstacles:
  - polygon: [[98, 0], [102, 0], [102, 120], [98, 120]]
agents:
  positions: [[40, 60]]
targets:
  positions: [[160, 60]]
  motion: stationary
controller:
  name: agent
  agent: {navigation: direct}
