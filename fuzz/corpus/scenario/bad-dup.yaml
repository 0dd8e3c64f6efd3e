steps: 10
steps: 20
