# A double integrator, the standard model of a fast positioning stage (a voice-coil
# or flexure stage well below its first resonance, and the plant of time-optimal
# servo designs such as PTOS): the acceleration is proportional to the command,
#   y'' = b u,  b = 1e6 1/s^2  (a command of 1 um accelerates the stage at 1 m/s^2).
# It has no stable steady state of its own: the NSC's reference feedforward comes
# from the steady-state equations [A B; C 0] [x_r; u_r] = [0; y_r], which give
# u_r = 0 and x_r = [y_r, 0] (docs/theory.md), and the design works as on (35).
#
#   pztsim run scenarios/examples/double_integrator.yaml
#   pztsim design scenarios/examples/double_integrator.yaml
name: double_integrator
description: >-
  Double integrator y'' = b u with the command saturated at +-12.5 um: NSC and the
  level-0 LQ gain on the steps of Table 1.

plant:
  type: state_space
  A: [[0, 1], [0, 0]]
  B: [0, 1e6]               # 1/s^2
  C: [1, 0]
  state_names: [position, velocity]
  state_units: [m, m/s]
  u_bar: "12.5 um"

controllers:
  # The design model is the plant itself, written in the companion form of (35)
  # (a1 = a2 = 0), so omega and zeta place the level-0 poles through (36)-(38):
  # (39) reads omega > 0 and (40) zeta^2 > 0.5.
  - name: nsc
    type: nsc
    design_model: {a1: 0, a2: 0, b_tilde: "1e6 1/s^2"}
    omega: "300 Hz"
    zeta: 0.785
  - name: lq
    type: lq
    design_model: {a1: 0, a2: 0, b_tilde: "1e6 1/s^2"}
    omega: "300 Hz"
    zeta: 0.785

cases: ["50 nm", "100 nm", "500 nm", "1 um", "3 um", "5 um", "8 um", "10 um"]

duration: "10 ms"
solver: {rtol: 1e-10, atol_scale: 1e-9}
output: {file: results/double_integrator.h5, grid: "10 us"}
comparison: {baseline: lq}
