# A Monte Carlo study of the staircase of staircase.yaml: each sample perturbs the
# plant's a1 and b~ (1 % normal), and each stair is one row of the table (columns
# case and segment), with its own settling time, overshoot, IAE and tracking error,
# and its own pass/fail on the specs (docs/montecarlo.md, "Staircases"). A stair
# that does not settle within its dwell is censored at the end of the stair.
#
# NSC and LQ are state feedback with a feedforward u_r computed from the nominal
# model: on a perturbed plant they settle with an offset of about (δa1 − δb~)·r,
# so the higher stairs leave the ±30 nm band more often than the low ones. The PID's
# integrator removes the offset, but it needs most of a 6 ms dwell to settle.
name: staircase_robustness
description: >-
  NSC, LQ and the anti-windup PID on the staircase 1, 3, 8, 4, 0.5 um of model (35),
  with a1 and b~ perturbed by 1 %: settling and tracking error per stair.

plant:
  type: model35
  a1: "-1.1109e6 1/s^2"
  a2: "-1.9227e3 1/s"
  b_tilde: "1.1409e6 1/s^2"
  u_bar: "12.5 um"

controllers:
  - name: nsc
    type: nsc
    omega: "300 Hz"
    zeta: 0.785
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
  - name: stairs
    type: staircase
    levels: ["1 um", "3 um", "8 um", "4 um", "0.5 um"]
    dwell: "6 ms"

duration: "30 ms"
output:
  file: results/staircase_robustness.h5
  grid: "10 us"
metrics:
  settle_band: "30 nm"
comparison:
  baseline: pid_aw
seed: 1

montecarlo:
  samples: 200
  seed: 1
  method: random
  parameters:
    - {path: plant.a1, distribution: normal, sigma: "1 %"}
    - {path: plant.b_tilde, distribution: normal, sigma: "1 %"}
  specs:
    - {name: settles_in_4ms, metric: settling_time_s, max: "4 ms"}
    - {name: rms_below_1500nm, metric: rms_error, max: "1.5 um"}
  position_limit: "1 mm"
