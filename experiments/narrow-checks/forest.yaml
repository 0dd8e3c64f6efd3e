name: forest-7
steps: 1500
arena: {width: 240, height: 90}
obstacles:
  - circle: {center: [70, 14], radius: 3}
  - circle: {center: [76.5, 27], radius: 3}
  - circle: {center: [70, 40], radius: 3}
  - circle: {center: [76.5, 53], radius: 3}
  - circle: {center: [70, 66], radius: 3}
  - circle: {center: [76.5, 79], radius: 3}
  - circle: {center: [83, 14], radius: 3}
  - circle: {center: [89.5, 27], radius: 3}
  - circle: {center: [83, 40], radius: 3}
  - circle: {center: [89.5, 53], radius: 3}
  - circle: {center: [83, 66], radius: 3}
  - circle: {center: [89.5, 79], radius: 3}
  - circle: {center: [96, 14], radius: 3}
  - circle: {center: [102.5, 27], radius: 3}
  - circle: {center: [96, 40], radius: 3}
  - circle: {center: [102.5, 53], radius: 3}
  - circle: {center: [96, 66], radius: 3}
  - circle: {center: [102.5, 79], radius: 3}
  - circle: {center: [109, 14], radius: 3}
  - circle: {center: [115.5, 27], radius: 3}
  - circle: {center: [109, 40], radius: 3}
  - circle: {center: [115.5, 53], radius: 3}
  - circle: {center: [109, 66], radius: 3}
  - circle: {center: [115.5, 79], radius: 3}
  - circle: {center: [122, 14], radius: 3}
  - circle: {center: [128.5, 27], radius: 3}
  - circle: {center: [122, 40], radius: 3}
  - circle: {center: [128.5, 53], radius: 3}
  - circle: {center: [122, 66], radius: 3}
  - circle: {center: [128.5, 79], radius: 3}
  - circle: {center: [135, 14], radius: 3}
  - circle: {center: [141.5, 27], radius: 3}
  - circle: {center: [135, 40], radius: 3}
  - circle: {center: [141.5, 53], radius: 3}
  - circle: {center: [135, 66], radius: 3}
  - circle: {center: [141.5, 79], radius: 3}
  - circle: {center: [148, 14], radius: 3}
  - circle: {center: [154.5, 27], radius: 3}
  - circle: {center: [148, 40], radius: 3}
  - circle: {center: [154.5, 53], radius: 3}
  - circle: {center: [148, 66], radius: 3}
  - circle: {center: [154.5, 79], radius: 3}
  - circle: {center: [161, 14], radius: 3}
  - circle: {center: [167.5, 27], radius: 3}
  - circle: {center: [161, 40], radius: 3}
  - circle: {center: [167.5, 53], radius: 3}
  - circle: {center: [161, 66], radius: 3}
  - circle: {center: [167.5, 79], radius: 3}
agents:
  count: 24
  region: {min: [5, 10], max: [55, 80]}
  min_spacing: 5
targets:
  count: 2
  motion: levy
  speed: 1.8
  region: {min: [195, 15], max: [230, 75]}
