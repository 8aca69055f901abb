# The amplifier's current limit binding: the stage chain of hifi_table1.yaml with
# a PZT of C_p = 20 uF (a larger stack; an assumed value) instead of 3 uF. The
# amplifier's slew limit is S = current_limit / capacitance = 0.3 A / 20 uF =
# 15 V/ms (1e5 V/s at 3 uF). A 10 um step needs about 50 V, and the NSC's 300 Hz
# design asks for it faster than 15 V/ms, so the amplifier runs at its current
# limit for part of the move (docs/models.md, section 5.1).
#
# The time on the limit is saturated_amp_slew_s in each run's metrics (HDF5) and
# saturated_amp_slew_ms in the CSV beside it. Measured with
#   pztsim run scenarios/examples/slew_limited.yaml -o /tmp/slew.h5 -q:
#   nsc    10 um: on the slew limit for 2.617 ms, settles in 6.482 ms (0.3 % overshoot)
#          (--set plant.amplifier.capacitance=3uF: never on the limit, 4.001 ms)
#   pid_aw 10 um: 2.081 ms on the limit, settles in 9.922 ms
#   1 um (both): never on the limit.
# The amplifier enters and leaves its slew limit at located events (54 located
# events in all in the nsc 10 um run). The inner loop's integrator has a tracking
# anti-windup on the amplifier's slew excess (docs/models.md, precompensator).
#
# An E-617-class amplifier gives a peak current for about 5 ms before it falls to
# its average current (current_limit): add it with, for example (the peak current
# is assumed, not a datasheet value),
#   --set "plant.amplifier.peak_current=0.6 A"
# (the peak slew 0.6 A / 20 uF = 30 V/ms lasts the whole move: nsc 0.577 ms on the
# limit, 4.139 ms), or with a peak that runs out during the move,
#   --set "plant.amplifier.peak_current=0.6 A" --set "plant.amplifier.peak_duration=0.5 ms"
# (nsc: 1.781 ms on the limit, 9.693 ms). That one is slower than with no peak at
# all: after the move, the NSC's last level rings at about 2.5 kHz on this stage
# (visible in all three variants, decaying over several ms), and the peak that runs
# out mid-move leaves it a larger error to ring with at the end of the slew (about
# 110 nm peak against 60 nm), so the last entry into the +-30 nm band comes later.

name: slew_limited
description: >-
  The stage chain with a 20 uF PZT: the amplifier's slew (current) limit binds
  on a 10 um step of the NSC and of the tuned PID with anti-windup.

plant:
  type: stage_chain
  u_bar: "12.5 um"           # the outer command is clipped at +-12.5 um, as in (1)
  amplifier: {gain: 10, bandwidth: "4.97 kHz", current_limit: "0.3 A", capacitance: "20 uF",
              v_min: "-20 V", v_max: "120 V"}
  sensor: {noise: "4.7 nm"}
  inner_loop: {type: integral_notch}

controllers:
  - name: nsc                # as in hifi_table1.yaml
    type: nsc
    timing: sampled
    state_source: estimated
    velocity_filter: "2 kHz"
    design_model: {fit: plant}
    omega: "300 Hz"
    zeta: 0.785

  - name: pid_aw             # the gains tuned in docs/reproduction.md
    type: pid_aw
    anti_windup: back_calculation
    kp: 0.5184
    ki: "483.4 1/s"
    kd: "1.091e-5 s"
    tf: "5.011e-5 s"
    tt: "2.722 ms"
    timing: sampled

cases: ["1 um", "10 um"]     # below and well above the slew limit

duration: "10 ms"
sampling:
  rate: "20 kHz"
solver:
  type: odeint               # as in hifi_table1.yaml
  rtol: 1e-7
  atol_scale: 1e-7
output:
  file: results/slew_limited.h5
  grid: "25 us"
metrics:
  settle_band: "30 nm"
comparison:
  baseline: pid_aw
seed: 1
