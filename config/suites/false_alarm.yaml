# False alarms: healthy machines only (mistuning and unbalance drawn per seed, constant speed
# and a slow 100 rpm speed wander), two minutes each: 0.4 machine-hours in total.
suite: false_alarm
description: healthy machines, 2 % mistuning, constant speed or a 100 rpm ramp, 120 s each
duration_s: 120.0
seeds: 6
base:
  mistuning: 0.02
  eccentricity: 8.0e-6   # m
  crack_depth_ratio: 0.0
sweep:
  speed_ramp: [[], [[0.0, 2850.0], [120.0, 2950.0]]]
