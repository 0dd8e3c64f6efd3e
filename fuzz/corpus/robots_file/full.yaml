robots:                       # agent i is the i-th robot
  - {id: r0, address: 192.168.1.10, marker: 1}        # port 1000 by default
  - {id: r1, address: "192.168.1.11:1000", marker: 2}
targets:                      # target k is the k-th marker
  - {marker: 101}
  - {marker: 102}
mocap: {bind: 0.0.0.0, port: 5005}   # where the pose datagrams arrive
safety:
  pose_timeout: 0.5           # s: a robot whose pose is older is stopped
  reply_timeout: 1.0          # s: a robot silent this long is reconnected
  startup_timeout: 5          # s: every robot must answer by then
  reconnect_interval: 1.0     # s between connection attempts
```
