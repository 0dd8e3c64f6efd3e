obstacles:
  - polygon: [[10, 10], [20, 20], [20, 10], [10, 20]]
