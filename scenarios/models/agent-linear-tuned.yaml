# The tuned linear rule (issue 41): experiments/train_linear.sh 300 10
# (56 s on this 2-core machine). Use: entrap run|compare SCENARIO --overlay scenarios/models/agent-linear-tuned.yaml
controller:
  agent:
    decision:
      allocation: seq
      weights:
        distance: 4.226164848617309
        count: 155.5146146084868
