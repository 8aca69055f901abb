# A Monte Carlo study of tracking: a 2 um triangle scan at a 50 Hz line rate and a
# 1 um sine at 200 Hz on model (35), with a1 and b~ perturbed by 3 %. Each trace,
# retrace and sine is one row of the table (columns case and segment), with its rms
# and peak tracking error over its measured window (the linear part of a line, the
# whole periods after the settle-in cycle of the sine) and the sine's gain and phase
# (docs/montecarlo.md, "Scans and sines"). A scan line does not settle: its rows are
# judged on the tracking error alone.
#
# The LQ is a set-point design re-targeted along the reference (docs/controllers.md):
# it lags a ramp by a constant error, and a sine by its closed loop's phase.
name: scan_robustness
description: >-
  LQ and the anti-windup PID of paper_table1 on a 2 um, 50 Hz triangle scan and a
  1 um, 200 Hz sine on model (35), with a1 and b~ perturbed by 3 %: tracking error
  per line and per sine.

plant:
  type: model35
  a1: "-1.1109e6 1/s^2"
  a2: "-1.9227e3 1/s"
  b_tilde: "1.1409e6 1/s^2"
  u_bar: "12.5 um"

controllers:
  - name: lq
    type: lq
    omega: "300 Hz"
    zeta: 0.785
  - name: pid_aw
    type: pid_aw
    anti_windup: back_calculation
    kp: 0.5184
    ki: "483.4 1/s"
    kd: "1.091e-5 s"
    tf: "5.011e-5 s"
    tt: "2.722 ms"

cases:
  - name: scan
    type: triangle
    amplitude: "2 um"
    line_rate: "50 Hz"          # a trace and a retrace of 10 ms each
    lines: 1
  - name: wave
    type: sine
    amplitude: "1 um"
    frequency: "200 Hz"
    cycles: 4
    settle_cycles: 1

duration: "20 ms"
output:
  file: results/scan_robustness.h5
  grid: "10 us"
metrics:
  settle_band: "30 nm"
comparison:
  baseline: pid_aw
seed: 1

montecarlo:
  samples: 200
  seed: 2
  method: random
  parameters:
    - {path: plant.a1, distribution: normal, sigma: "3 %"}
    - {path: plant.b_tilde, distribution: normal, sigma: "3 %"}
  specs:
    - {name: rms_below_300nm, metric: rms_error, max: "300 nm"}
  position_limit: "1 mm"
