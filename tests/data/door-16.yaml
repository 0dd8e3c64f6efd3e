name: door-16
description: A 6 m wall across the arena with one 16 m door; 6 agents on one side, a stationary target on the other (docs/guides/navigation.md, narrow doors)
steps: 800
arena: {width: 200, height: 120}
obstacles:
  - polygon: [[97, 0], [103, 0], [103, 52.0], [97, 52.0]]
  - polygon: [[97, 68.0], [103, 68.0], [103, 120], [97, 120]]
agents: {count: 6, region: {min: [10, 10], max: [60, 110]}, min_spacing: 6}
targets: {positions: [[160, 60]], motion: stationary, clearance: 10}
metrics: {sectors: 3}
controller: {name: agent, agent: {navigation: geodesic}}
