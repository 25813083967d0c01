# False alarms: healthy machines only, at the rig's realistic defaults (sensor noise, probe
# runout, ADC, keyphasor jitter, G2.5 unbalance, 1.5 % mistuning drawn per seed), each at a
# constant speed in a 50 rpm band (2875, 2900, 2925 rpm), five minutes each:
# 5 seeds x 3 speeds x 300 s = 1.25 machine-hours (1.0 h after the monitor's 60 s baseline).
# A slow speed wander (speed_ramp: [[0, 2900], [75, 2925], [150, 2900], ...]) is the better
# test, but the stepper runs a speed ramp at ~4x real time today (a schedule rebuilds the model
# every 0.01 s tick), 60x slower than a constant speed: add it when that is fixed.
#   bladerotor dataset config/suites/false_alarm.yaml --out fa_ds
#   bladerotor score fa_ds --detector builtin
suite: false_alarm
description: healthy machines at the realistic defaults, 2875/2900/2925 rpm, 300 s each
duration_s: 300.0
seeds: 5
base:
  crack_depth_ratio: 0.0
sweep:
  speed_rpm: [2875.0, 2900.0, 2925.0]
