# A staircase on model (35) of Zheng & Fu (2011) (the plant of paper_table1.yaml):
# five stairs up and down with a dwell of 6 ms each. Each stair is a segment with
# its own settling time, overshoot and IAE, relative to that stair's level and the
# one before it (docs/scenario-format.md, case type staircase). The NSC and the LQ
# are designed for the largest stair or level (8 um here) and re-targeted at each
# stair: their reference state follows r and the NSC re-selects its level from the
# state at the switch (docs/controllers.md).
name: staircase
description: >-
  NSC, LQ and the anti-windup PID of paper_table1 on a staircase 1 um, 3 um, 8 um,
  4 um, 0.5 um on model (35), settling per stair.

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
    dwell: "6 ms"              # every stair; or dwells: [...], one per level

duration: "30 ms"
output:
  file: results/staircase.h5
  grid: "10 us"
metrics:
  settle_band: "30 nm"
comparison:
  baseline: pid_aw
seed: 1
