# A third-order state-space plant: the double integrator of double_integrator.yaml
# driven through a first-order actuator lag (an amplifier or a current loop),
#   a' = (u - a) / tau,   y'' = b a,   b = 1e6 1/s^2,  tau = 100 us (1.6 kHz),
# with the state x = [position (m), velocity (m/s), actuator output a (m)], declared
# with state_names and state_units (a general state-space model says nothing about
# its states; without them the files mark the units "unknown").
#
# The design model is the plant itself (A, B, C below). omega and zeta only
# parameterise the 2-state companion form, so this design is given by Q-bar; the
# level-0 poles are then about 290 Hz with damping 0.84 (pztsim design prints them
# through the gains). `nsc` and `lq` read the exact state; `nsc_observer` estimates
# it with a sampled Kalman observer on the same model, from the position alone.
name: double_integrator_lag
description: >-
  Double integrator behind a 100 us actuator lag (3 states): NSC, LQ and NSC with a
  sampled Kalman observer, the command saturated at +-12.5 um.

plant:
  type: state_space
  A: [[0, 1, 0], [0, 0, 1e6], [0, 0, -1e4]]
  B: [0, 0, 1e4]
  C: [1, 0, 0]
  state_names: [position, velocity, actuator]
  state_units: [m, m/s, m]
  u_bar: "12.5 um"

controllers:
  - name: nsc
    type: nsc
    design_model:
      A: [[0, 1, 0], [0, 0, 1e6], [0, 0, -1e4]]
      B: [0, 0, 1e4]
      C: [1, 0, 0]
    Q: [[8e10, 0, 0], [0, 2e4, 0], [0, 0, 1e9]]
  - name: lq
    type: lq
    design_model:
      A: [[0, 1, 0], [0, 0, 1e6], [0, 0, -1e4]]
      B: [0, 0, 1e4]
      C: [1, 0, 0]
    Q: [[8e10, 0, 0], [0, 2e4, 0], [0, 0, 1e9]]
  - name: nsc_observer
    type: nsc
    design_model:
      A: [[0, 1, 0], [0, 0, 1e6], [0, 0, -1e4]]
      B: [0, 0, 1e4]
      C: [1, 0, 0]
      state_names: [position, velocity, actuator]
      state_units: [m, m/s, m]
    Q: [[8e10, 0, 0], [0, 2e4, 0], [0, 0, 1e9]]
    timing: sampled
    state_source: observer
    observer: {design: kalman, process_noise: "10 nm", measurement_noise: "1 nm"}

cases: ["50 nm", "500 nm", "1 um", "5 um", "10 um"]

duration: "10 ms"
sampling: {rate: "20 kHz"}
solver: {rtol: 1e-10, atol_scale: 1e-9}
output: {file: results/double_integrator_lag.h5, grid: "10 us"}
comparison: {baseline: lq}
