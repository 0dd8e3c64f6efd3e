robots:
  - {id: a, address: 127.0.0.1, marker: 1}
targets: [{marker: 9}]
