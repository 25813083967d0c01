# Blade tip timing against the shaft detector (issue 20): run-ups through the blades' first
# bending crossing with engine order 7 (the 7 vanes; 3420-3456 rpm, fn 399-403 Hz: doc/btt.md),
# healthy machines and a crack of depth 0.1-0.4 on one blade (blade 2), at the rig's realistic
# defaults (shaft probes, BTT probes, clock, noise, 1.5 % mistuning drawn per seed) and the
# monitor's defaults (shaft: a 60 s baseline per 50 rpm band; BTT: a 3000-revolution baseline
# at each steady speed, then every 500 steady revolutions the short window and the last 3000
# judged against it):
#   0-75 s      3200 rpm   healthy: the BTT baseline at 3200 rpm (learned by ~58 s), the
#                          shaft band at 3200 learned
#   75-85 s     -> 3700    healthy run-up through EO 7 at 50 rpm/s (the BTT EO 7 baseline)
#   85-160 s    3700 rpm   the shaft band and the BTT baseline at 3700 (by ~137 s) learned
#   160-170 s   -> 3200    coast-down through EO 7
#   172 s       the crack appears (none on the healthy machines)
#   170-200 s   3200 rpm   the BTT short windows after the crack (2 of 500 revolutions)
#   200-210 s   -> 3700    run-up through EO 7 with the crack (its frequency judged)
#   210-270 s   3700 rpm   short windows, and the last 3000 revolutions by ~262 s; the shaft
#                          detector judges for 60 s more
# 3 seeds: 3 healthy machines (0.225 machine-hours) and 12 cracked scenarios.
#   bladerotor dataset config/suites/btt.yaml --out btt_ds
#   bladerotor score btt_ds          # shaft detector, BTT detector and either of them
suite: btt
description: blade tip timing vs shaft detector, run-ups 3200-3700 rpm through the blades' EO 7 crossing, healthy and a crack 0.1-0.4 on blade 2 at 172 s, 270 s each
duration_s: 270.0
seeds: 3
base:
  speed_rpm: 3200.0
  scenario: '0: speed_rpm=3200; 75: speed_rpm=3200; 85: speed_rpm=3700; 160: speed_rpm=3700;
    170: speed_rpm=3200; 200: speed_rpm=3200; 210: speed_rpm=3700'
  crack_blades: [2]
sweep:
  crack_depth_ratio: [0.0, 0.1, 0.2, 0.3, 0.4]
  crack_onset_s: [172.0]
