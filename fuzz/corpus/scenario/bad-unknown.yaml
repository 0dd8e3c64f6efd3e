agents: {cuont: 3}
