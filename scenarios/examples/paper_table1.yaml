# Table 1 of Zheng & Fu, "Nested Switching Control Design for Fast PZT Actuated
# Nanopositioning" (IFAC 2011): settling times of the NSC against PID for steps
# from 50 nm to 10 um, here on the design model (35) itself.
#
# Copy this file to start a scenario of your own. The format is described in
# docs/scenario-format.md; `pztsim list` prints every key with its unit, default
# and rule. A quantity is a plain number in SI units (m, s, Hz, rad/s) or a string
# "VALUE UNIT" such as "500 nm", "12.5 um", "20 kHz", "300 Hz". Any key can be
# overridden on the command line, e.g.  --set controllers[0].zeta=0.8
name: paper_table1
description: >-
  Table 1 of Zheng & Fu (2011): NSC, the PID (53) as printed, the level-0 LQ
  gain alone and a PID with anti-windup, on model (35) with the input
  saturated at +-12.5 um.

# The plant: model (35) in positive-gain form
#   x' = [0 1; a1 a2] x + [0; b_tilde] sat(u),  y = [1 0] x,  x = [y, y'].
# (The paper writes -b_tilde; flipping the sign of the input flips the gains and
# leaves the NSC loop unchanged, and a PID with positive gains needs this form.)
plant:
  type: model35
  a1: "-1.1109e6 1/s^2"
  a2: "-1.9227e3 1/s"
  b_tilde: "1.1409e6 1/s^2"
  u_bar: "12.5 um"          # saturation sigma_p at +-u_bar: the PZT travel range

controllers:
  # The nested switching controller of Section 3.5. omega and zeta place the
  # level-0 poles at (-zeta +- j sqrt(1 - zeta^2)) omega and set Q-bar through
  # (36)-(38); they must satisfy (39) omega > sqrt(|a1|) and (40). "300 Hz" is
  # taken as 2 pi 300 rad/s: with the paper's 2 pi 280 rad/s and zeta = 0.785,
  # (40) fails (q2 < 0), see docs/theory.md.
  - name: nsc
    type: nsc
    timing: continuous        # continuous | sampled (at sampling.rate)
    state_source: exact       # exact | estimated (filtered backward difference)
    omega: "300 Hz"
    zeta: 0.785
    switching: latch_inward   # latch_inward | hysteresis

  # The PID (53) exactly as printed: u = (kp + ki/s + kd s/(tf s + 1)) (r - y).
  # On this plant it is slow (its integral gain looks mis-transcribed); it is
  # kept under its own name for the record.
  - name: pid53
    type: pid
    kp: 0.42
    ki: "17.5 1/s"
    kd: "7e-5 s"
    tf: "6.36e-5 s"
    timing: continuous

  # The level-0 LQ gain K_0 of the same design alone: no switching.
  - name: lq
    type: lq
    omega: "300 Hz"
    zeta: 0.785

  # A PID with back-calculation anti-windup, the baseline of the comparison.
  - name: pid_aw
    type: pid_aw
    anti_windup: back_calculation   # back_calculation | conditional | clamping
    # Tuned as the paper says of its PID: the least total settling time over
    # these eight steps with a command that never saturates. These gains come
    # from the retired random search tools/tune_pid_aw.py --unsaturated (sum
    # 33.2 ms) and are kept as they are (tests depend on them); `pztsim tune`
    # now does this search (docs/tuning.md) and finds faster gains under the
    # same rule: see scenarios/examples/paper_table1_tuned.yaml and
    # docs/reproduction.md section 1. The anti-windup only acts if a
    # disturbance or a different scenario drives it into the limit.
    kp: 0.5184
    ki: "483.4 1/s"
    kd: "1.091e-5 s"
    tf: "5.011e-5 s"
    tt: "2.722 ms"           # tracking time constant of the back-calculation

# The steps of Table 1 (a bare quantity is a case named step_<N>nm).
cases:
  - "50 nm"
  - "100 nm"
  - "500 nm"
  - "1 um"
  - "3 um"
  - "5 um"
  - "8 um"
  - "10 um"

duration: "10 ms"           # simulated time per case

sampling:
  rate: "20 kHz"            # the paper's DSP; used by controllers with timing: sampled

# Every loop here is affine between its events (model (35), the saturation in a fixed
# region, each controller in a fixed mode), so the exact solver applies: one matrix
# exponential per 10 us step, events located on the exact solution. It agrees with
# CVODE at rtol 1e-13 to every printed digit and is several times as fast
# (docs/performance.md). With `type: cvode`, use rtol 1e-10 and atol_scale 1e-9
# (1 fm on position, 10 pm/s on velocity).
solver:
  type: exact

output:
  file: results/paper_table1.h5
  grid: "10 us"

metrics:
  settle_band: "30 nm"      # settled once |y - r| <= 30 nm for good (the paper's band)

comparison:
  baseline: pid_aw          # improvements in the table are relative to this controller
