agents: {positions: [[10, 10], [10.5, 10]]}
