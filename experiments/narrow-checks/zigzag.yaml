name: zigzag-6
steps: 1500
arena: {width: 240, height: 160}
obstacles:
  # A corridor 6 m wide with two bends: in at y 77-83 from the left, up a
  # vertical leg, out at y 127-133 to the right.
  - polygon: [[80, 0], [120, 0], [120, 77], [80, 77]]
  - polygon: [[80, 83], [114, 83], [114, 160], [80, 160]]
  - polygon: [[120, 77], [160, 77], [160, 127], [120, 127]]
  - polygon: [[120, 133], [160, 133], [160, 160], [120, 160]]
agents:
  count: 12
  region: {min: [10, 50], max: [60, 110]}
  min_spacing: 6
targets:
  positions: [[205, 140], [205, 40]]
  motion: stationary
