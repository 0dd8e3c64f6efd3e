# GRN tuned on paper-two-targets (experiments/reproduce_tuned.sh 2000): NSGA-II, 2000 evaluations of
# seeds 1 to 20, minimising the time to entrap both targets at once and maximising the mean sector
# occupancy with the mean smallest inter-agent distance >= 2 m; the front's fastest point.
# Held-out results (seeds 1001 to 1100) in docs/results/experiments.md. Use: --overlay THIS_FILE
# GRN runs with agents.a_max=8 in every comparison here: add --set agents.a_max=8.
controller:
  grn:
    speed: 2.405027309096907
    pattern:
      R_entrap: 19.660275392273864
      group_distance: 40.41902823856224
      shape_h: -1.0210328208662713
    dynamics:
      a: 11.75308048013278
      m: 1.126043180408867
      c: 10.539591093390818
      k: 10.181523913090821
      z_gain: 8.872398507821819
      d_n: 24.426238408591605
      d_obs: 11.526212947411231
  name: grn
