description: |
  a "block
  text
steps: 5
