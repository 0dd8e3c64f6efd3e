name: gap-at-wall-7
steps: 1000
arena: {width: 200, height: 120}
obstacles:
  # A wall from the top down to y = 7: the only way is a 7 m gap between
  # its end and the arena's bottom wall.
  - polygon: [[98, 7], [102, 7], [102, 120], [98, 120]]
agents:
  count: 12
  region: {min: [10, 20], max: [60, 100]}
  min_spacing: 6
targets:
  positions: [[160, 60]]
  motion: stationary
