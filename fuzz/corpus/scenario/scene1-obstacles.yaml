name: scene1-obstacles
description: One Levy target at 2.6 m/step among complex obstacles (circles, convex and non-convex polygons), like the paper's Fig. 1(a)
steps: 1000
seed: 1
arena: {width: 250, height: 250}
obstacles:
  - circle: {center: [70, 175], radius: 18}
  - circle: {center: [185, 70], radius: 14}
  - circle: {center: [125, 125], radius: 10}
  # An L-shaped (non-convex) block.
  - polygon: [[30, 60], [90, 60], [90, 75], [45, 75], [45, 120], [30, 120]]
  # A U-shaped (non-convex) pocket opening upward.
  - polygon: [[150, 150], [215, 150], [215, 215], [200, 215], [200, 165], [165, 165], [165, 215], [150, 215]]
  # A triangle and a slanted bar.
  - polygon: [[110, 20], [150, 20], [130, 50]]
  - polygon: [[95, 195], [105, 190], [135, 235], [125, 240]]
agents:
  count: 12
  region: {min: [10, 10], max: [60, 50]}
  min_spacing: 6
  v_limit: 4
  a_max: 1
targets:
  count: 1
  motion: levy
  speed: 2.6      # m/step (section 4.1)
  region: {min: [100, 80], max: [220, 140]}
controller:
  name: agent
