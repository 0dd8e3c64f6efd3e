name: scene2-passages
description: One Levy target at 2.6 m/step behind walls with narrow passages (24 m gaps) and a zig-zag corridor, like the paper's Fig. 1(b)
steps: 1000
seed: 1
arena: {width: 250, height: 250}
obstacles:
  # A wall across the arena at x = 80 to 90 with two 24 m gaps.
  - polygon: [[80, 0], [90, 0], [90, 60], [80, 60]]
  - polygon: [[80, 84], [90, 84], [90, 166], [80, 166]]
  - polygon: [[80, 190], [90, 190], [90, 250], [80, 250]]
  # A zig-zag (non-convex) barrier in the middle.
  - polygon: [[130, 40], [145, 40], [165, 90], [145, 140], [165, 190], [150, 190], [130, 140], [150, 90]]
  # Pillars that narrow the far side.
  - circle: {center: [205, 60], radius: 12}
  - circle: {center: [205, 190], radius: 12}
agents:
  count: 12
  region: {min: [10, 80], max: [60, 170]}
  min_spacing: 6
  v_limit: 4
  a_max: 1
targets:
  count: 1
  motion: levy
  speed: 2.6
  region: {min: [180, 100], max: [235, 150]}
controller:
  name: agent
