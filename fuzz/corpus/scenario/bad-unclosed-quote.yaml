name: "abc
steps: 10
