# False alarms: healthy machines only, at the rig's realistic defaults (sensor noise, probe
# runout, ADC, keyphasor jitter, G2.5 unbalance, 1.5 % mistuning drawn per seed), at a constant
# 2900 rpm or with a slow 50 rpm (peak to peak) speed wander, five minutes each:
# 8 seeds x 2 x 300 s = 1.33 machine-hours (1.07 h after the monitor's 60 s baseline).
#   bladerotor dataset config/suites/false_alarm.yaml --out fa_ds
#   bladerotor score fa_ds --detector builtin
suite: false_alarm
description: healthy machines at the realistic defaults, 2900 rpm constant or wandering 2875-2925 rpm, 300 s each
duration_s: 300.0
seeds: 8
base:
  crack_depth_ratio: 0.0
sweep:
  speed_ramp: [[], [[0.0, 2900.0], [75.0, 2925.0], [150.0, 2900.0], [225.0, 2875.0],
                    [300.0, 2900.0]]]
