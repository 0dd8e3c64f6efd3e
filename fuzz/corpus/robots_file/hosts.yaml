robots:
  - {id: a, address: 999.1.1.1, marker: 1}
  - {id: b, address: "epuck-2.lab:1000", marker: 2}
targets: [{marker: 3}]
