name: epuck-arena
description: The paper's real-world setting (section 5) - 10 E-puck2 robots (differential drive, 10 Hz), 2 Levy targets, 3 m x 3 m with obstacles, 5 sectors, tracker noise and latency
# Everything in metres and control periods of 0.1 s. The paper's simulation
# parameters are carried over by similarity: lengths times s = 3/250 = 0.012
# (the arena's ratio) and one paper step = tau = 3.7266 control periods, the
# tau at which the paper's 4 m/step becomes the E-puck2's top speed
# (1000 steps/s = 0.1288 m/s = 0.012880 m per period). So speeds scale by
# s/tau, accelerations by s/tau^2 and gains (1/step) by 1/tau.
# docs/guides/robots.md derives each value.
steps: 1800          # 180 s
seed: 1
time: {control_rate: 10}   # Hz: one step is 0.1 s
arena: {width: 3, height: 3}
obstacles:
  - circle: {center: [1.0, 2.1], radius: 0.15}
  - circle: {center: [2.2, 0.9], radius: 0.12}
  - polygon: [[1.45, 1.2], [1.75, 1.2], [1.75, 1.35], [1.45, 1.35]]
agents:
  model: differential
  count: 10
  # Robots start together along one side, as they are put down by hand.
  region: {min: [0.15, 0.15], max: [0.9, 0.9]}
  min_spacing: 0.14    # two body diameters
  clearance: 0.08
  drive:
    wheel_radius: 0.0205     # m
    wheel_separation: 0.053  # m
    steps_per_turn: 1000
    max_wheel_speed: 1000    # steps/s
    heading_gain: 0.8
    wheel_noise: 0.05        # 5 % per wheel, per period
sensing:
  position_noise: 0.002   # m: 2 mm, a motion-capture system's order
  heading_noise: 0.02     # rad
  latency: 1              # one control period from the tracker to the robot
  loss: 0.05              # 5 % of Wi-Fi packets
targets:
  count: 2
  motion: levy
  speed: 0.0058       # m per period = 0.058 m/s (the paper's 1.8 m/step, scaled)
  flight_scale: 0.24  # m (20 m scaled)
  clearance: 0.25     # m: the ring of R_entrap fits between target and wall
  region: {min: [1.2, 1.6], max: [2.6, 2.6]}
controller:
  name: agent
  agent:
    v_f: 0.00322
    C_t: 1
    a_t: 0.000432
    p_t: 0.0537
    R_entrap: 0.192
    r_arep: 0.264
    p_arep: 0.134
    r_trep: 0.24
    p_trep: 0.134
    wall: {r_wall: 0.096, C_d: 3, a_d: 0.000691, p_d: 0.1073, v_shill: 0.01288}
    decision:
      weights: {distance: 1, count: 0.24}   # the count weight 20 per agent, times s
      count_radius: 0.384
metrics:
  sectors: 5
  sector_radius: 0.384
  count_radius: 0.384
