# The loop of paper_table1.yaml on the fifth-order plant (1) of Zheng & Fu,
#   P(s) = 1 / ((tau0 s + 1)^2 (tau1 s + 1)^3),
# while the NSC and LQ controllers are still designed on model (35)
# (design_model left at its default). See paper_table1.yaml for the keys.
#
# State of the NSC/LQ loop: with state_source: exact the controller gets
# [y, y'] of plant (1), the velocity being the exact derivative of the plant's
# output (not an estimate), so only the model mismatch is tested here.
#
# DC mismatch: model (35) has DC gain b_tilde/|a1| = 1.027, plant (1) has 1:
# 2.7 % apart. The NSC has no integral action, so on plant (1) it leaves a
# steady error of about 0.8 ... 2.7 % of the step (its reference feedforward H
# is computed for (35)). That is outside the +-30 nm band for steps beyond a few
# micrometres, so those NSC cases do not settle; the PIDs remove the error.
name: paper_table1_plant1
description: >-
  Table 1 of Zheng & Fu (2011) on plant (1), with the NSC and LQ designed on
  model (35): the model mismatch, including the 2.7 % DC gain error.

plant:
  type: plant1
  tau0: "0.8 ms"
  tau1: "32 us"
  u_bar: "12.5 um"

controllers:
  - name: nsc
    type: nsc
    timing: continuous
    state_source: exact       # [y, y'] from plant (1) itself (exact derivative of its output)
    omega: "300 Hz"
    zeta: 0.785
    switching: latch_inward
    # design_model: not given -> model (35): a1 = -1.1109e6, a2 = -1.9227e3, b_tilde = 1.1409e6

  - name: pid53
    type: pid
    kp: 0.42
    ki: "17.5 1/s"
    kd: "7e-5 s"
    tf: "6.36e-5 s"
    timing: continuous

  - name: lq
    type: lq
    omega: "300 Hz"
    zeta: 0.785

  - name: pid_aw
    type: pid_aw
    anti_windup: back_calculation   # back_calculation | conditional | clamping
    # Tuned as the paper says of its PID: the least total settling time over
    # these eight steps with a command that never saturates. These gains come
    # from the retired random search tools/tune_pid_aw.py --unsaturated (sum
    # 33.2 ms on model (35)) and are kept as they are (tests depend on them);
    # `pztsim tune` now does this search (docs/tuning.md): see
    # scenarios/examples/paper_table1_tuned.yaml. The anti-windup only acts if a
    # disturbance or a different scenario drives it into the limit.
    kp: 0.5184
    ki: "483.4 1/s"
    kd: "1.091e-5 s"
    tf: "5.011e-5 s"
    tt: "2.722 ms"           # tracking time constant of the back-calculation

cases:
  - "50 nm"
  - "100 nm"
  - "500 nm"
  - "1 um"
  - "3 um"
  - "5 um"
  - "8 um"
  - "10 um"

duration: "10 ms"

sampling:
  rate: "20 kHz"

# Plant (1) and the controllers are affine between events: the exact solver applies
# (docs/performance.md; it agrees with CVODE at rtol 1e-12 in every settling time
# within 10 ns, tests/reproduction/test_exact_solver.cpp).
solver:
  type: exact

output:
  file: results/paper_table1_plant1.h5
  grid: "10 us"

metrics:
  settle_band: "30 nm"

comparison:
  baseline: pid_aw
