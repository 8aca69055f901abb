# A robustness study of the paper's loop (Zheng & Fu 2011, model (35)): how do the
# NSC, its level-0 LQ gain and a PID with anti-windup compare when the plant varies
# from unit to unit? The 5 um step is the one where the NSC switches levels.
#
# Every controller is designed once on the nominal model (35) as printed and faces
# each sample's perturbed plant (montecarlo.design: nominal), as a fielded
# controller does. a1, a2 and b_tilde vary by a normal factor with sigma = 3 % of
# their nominal values: the order of the spread of a stage's first resonance and
# gain between units and with temperature (an assumption, not a measured spread;
# docs/montecarlo.md). Run it with
#   pztsim montecarlo scenarios/examples/paper_robustness.yaml
# and replay any row of the table with --replay K.
name: paper_robustness
description: >-
  NSC, LQ and PID with anti-windup on model (35) with a1, a2 and b_tilde each
  perturbed by a normal 3 % factor, 5 um step, designs on the nominal model.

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

# The loops are affine between events, so the exact solver applies: matrix exponentials
# between located events, exact to rounding, and about twice as fast here as
# Dormand-Prince (odeint) at rtol 1e-8 (docs/performance.md). At the nominal point and
# the +-3 sigma corners it agrees with CVODE at rtol 1e-10 within 1 us in settling time
# and 1e-4 relative in IAE and overshoot (tests/reproduction/test_study_tolerance.cpp).
solver:
  type: exact

output:
  file: results/paper_robustness.h5
  grid: "10 us"

metrics:
  settle_band: "30 nm"

montecarlo:
  samples: 2000
  seed: 1
  method: random
  parameters:
    - {path: plant.a1, distribution: normal, sigma: "3 %"}
    - {path: plant.a2, distribution: normal, sigma: "3 %"}
    - {path: plant.b_tilde, distribution: normal, sigma: "3 %"}
  specs:
    - {name: settles_in_4ms, metric: settling_time_s, max: "4 ms"}
    - {name: overshoot_5pct, metric: overshoot, max: "5 %"}
  # A loop that runs away is recorded as unstable and stopped.
  position_limit: "1 mm"
