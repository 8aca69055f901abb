# The shoot-out: Table 1 of Zheng & Fu (2011) on model (35), the paper's NSC and
# LQ against the controllers a servo engineer would field instead for fast
# saturated steps (PTOS, composite nonlinear feedback, constrained MPC) and a
# tuned PID with anti-windup, beside the time-optimal bound of each step
# (`pztsim bound scenarios/examples/shootout.yaml`: no controller can settle
# faster). The controllers and their parameters are described in
# docs/controllers.md, the bound in docs/bound.md; the table and figure are in
# docs/reproduction.md, "The shoot-out".
#
# Every controller here uses the exact state and its own default parameters
# unless a comment says otherwise: none was tuned for this file except pid_aw.
name: shootout
description: >-
  Table 1 on model (35): NSC, LQ, tuned PID with anti-windup, PTOS, CNF and MPC,
  with the input saturated at +-12.5 um, against the time-optimal bound.

plant:
  type: model35
  a1: "-1.1109e6 1/s^2"
  a2: "-1.9227e3 1/s"
  b_tilde: "1.1409e6 1/s^2"
  u_bar: "12.5 um"

controllers:
  # The nested switching controller of Section 3.5 (as in paper_table1.yaml).
  - name: nsc
    type: nsc
    omega: "300 Hz"
    zeta: 0.785

  # Its level-0 LQ gain alone.
  - name: lq
    type: lq
    omega: "300 Hz"
    zeta: 0.785

  # The PID with back-calculation anti-windup tuned by pztsim tune for the least
  # total settling time with at most 2 % overshoot (rule B of paper_table1_tuned.yaml).
  - name: pid_aw
    type: pid_aw
    anti_windup: back_calculation
    kp: 9.9981
    ki: "4966.34 1/s"
    kd: "0.00296976 s"
    tf: "3.72237e-06 s"
    tt: "0.00175344 s"

  # The proximate time-optimal servomechanism for the damped model (35): brakes
  # along alpha = 90 % of the model's own time-optimal deceleration curve, then a
  # linear region with its poles at omega = 2 pi 1 kHz.
  - name: ptos
    type: ptos
    omega: "1 kHz"
    alpha: 0.9

  # Composite nonlinear feedback: a lightly damped linear gain (zeta 0.3 at
  # 1 kHz) whose damping rho(e) raises as the output nears the target.
  - name: cnf
    type: cnf
    omega: "1 kHz"
    zeta: 0.3

  # Linear MPC at the paper's 20 kHz DSP rate, horizon 20 samples (1 ms), with
  # |u| <= u_bar in the QP and the DARE solution as terminal cost.
  - name: mpc
    type: mpc
    horizon: 20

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

solver:
  type: cvode
  rtol: 1e-10
  atol_scale: 1e-9

output:
  file: results/shootout.h5
  grid: "10 us"

metrics:
  settle_band: "30 nm"

comparison:
  baseline: nsc
  # The time-optimal bound of each step as one more column, "bound" (its input
  # played back open loop through the plant; docs/bound.md). About 25 s the
  # first time on two cores (36 s with --threads 1: each case's least-variation
  # input is an LP), then a fraction of a second: the bounds are cached on disk.
  bound: true
