# Actuator study: how much balance would another actuator buy? The Mina v2 BSBs at the paper run's
# row with (a) the paper's LLA, (b) the LLA with twice its motor's stall torque, (c) at every joint a
# motor and gearbox built like paper 002's Generation One (24:1, 7.2 Nm motor, 60 Nm structural
# peak, 80 r/min peak output speed) and (d) no actuator limits at all (human passive torques and
# contact only; the NLP then has no finite optimum, and the variant reports the certified values
# of its tighter one). Run: make study STUDY=actuators (docs/studies.md).
studies:
  actuators:
    title: joint actuator
    modes: [single, double]
    variants:
      lla:
        label: "LLA (paper run)"
      lla_twice_stall:
        label: "LLA, twice the stall torque"
        config: {bsb: {actuator: {stall_torque_scale: 2.0}}}
        tighter: lla
      generation_one:
        label: "Generation One at every joint"
        config: {bsb: {actuator: {model: fixed_ratio, generation: 1}}}
      no_limits:
        label: "no actuator limits"
        config: {bsb: {actuator: {model: none}}}
        tighter: lla_twice_stall
