# Settling time against the design's omega and zeta (Zheng & Fu 2011, model (35)):
# a grid study of the NSC, its level-0 LQ gain and the PID with anti-windup, on the
# nominal plant, for the 5 um step (where the NSC switches levels). The NSC and the
# LQ gain share each grid point's omega and zeta (a tied parameter: `also`), so a
# row compares them at the same design; pid_aw, which has no omega, is the
# baseline on every row.
#
# The paper's illustration is omega = 2 pi 300 rad/s, zeta = 0.785; this asks how
# far from its best that is. A grid point where the design is refused stays in the
# table as a failed row with the reason: the paper's condition (40),
# zeta^2 > (2 a1 + a2^2) / (4 omega^2) + 1/2, needs omega above about 300 Hz at
# zeta = 0.785 and 260 Hz at 0.85 (docs/theory.md). Run it with
#   pztsim montecarlo scenarios/examples/omega_sweep.yaml
# and plot the table with
#   /usr/bin/python3 tools/plot_omega_sweep.py results/omega_sweep.h5
# (docs/reproduction.md shows the result).
name: omega_sweep
description: >-
  NSC, LQ and pid_aw on model (35), 5 um step, settling time against the design's
  omega (200 ... 600 Hz) and zeta (0.785, 0.85, 0.9): a grid study.

plant:
  type: model35
  a1: "-1.1109e6 1/s^2"
  a2: "-1.9227e3 1/s"
  b_tilde: "1.1409e6 1/s^2"
  u_bar: "12.5 um"

controllers:
  - name: nsc
    type: nsc
    timing: continuous
    state_source: exact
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
  - "5 um"

duration: "10 ms"

# As paper_robustness.yaml (tests/reproduction/test_study_tolerance.cpp).
solver:
  type: odeint
  rtol: 1e-8
  atol_scale: 1e-9

output:
  file: results/omega_sweep.h5
  grid: "10 us"

metrics:
  settle_band: "30 nm"

montecarlo:
  method: grid
  parameters:
    - path: controllers[0].omega
      also: ["controllers[1].omega"]
      levels: ["200 Hz", "250 Hz", "300 Hz", "350 Hz", "400 Hz", "450 Hz", "500 Hz", "550 Hz", "600 Hz"]
    - path: controllers[0].zeta
      also: ["controllers[1].zeta"]
      levels: [0.785, 0.85, 0.9]
  specs:
    - {name: settles_in_4ms, metric: settling_time_s, max: "4 ms"}
