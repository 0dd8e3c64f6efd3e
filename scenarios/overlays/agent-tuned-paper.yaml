# AGENT tuned on paper-two-targets (experiments/reproduce_tuned.sh 2000): NSGA-II, 2000 evaluations of
# seeds 1 to 20, minimising the time to entrap both targets at once and maximising the mean sector
# occupancy with the mean smallest inter-agent distance >= 2 m; the front's fastest point.
# Held-out results (seeds 1001 to 1100) in docs/results/experiments.md. Use: --overlay THIS_FILE
controller:
  agent:
    v_f: 0.4754518822051375
    C_t: 2.344659773723651
    a_t: 1.3035422342176397
    p_t: 0.9074112695915391
    r_arep: 26.570544427135623
    p_arep: 0.3480255616025046
    r_trep: 19.06354030045579
    p_trep: 0.38183704677579916
    R_entrap: 19.907163126561265
    decision:
      weights:
        count: 40.26807975454954
      hysteresis: 19.07520105917893
  name: agent
