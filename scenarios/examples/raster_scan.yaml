# The standard AFM imaging test: a 10 um triangle (raster) scan at 10 Hz and 100 Hz
# line rates on the full stage chain of hifi_table1.yaml (DSP at 20 kHz, 16-bit
# DAC, inner loop, amplifier, Bouc-Wen PZT, flexure with 2.5 and 8 kHz modes,
# capacitive sensor with 4.7 nm rms noise). Each trace and retrace is a segment;
# the tracking error (rms and peak of y - r) is taken over its linear part, 10 %
# of the trace or retrace left out at each turnaround (turnaround: 0.1).
#
# The NSC is designed for the 10 um span and follows r(t) as a sequence of set
# points (its reference state x_r r(t)/10 um, without the reference's velocity):
# on a ramp it lags by its velocity error (docs/controllers.md). The anti-windup
# PID follows r(t) with its integral action.
name: raster_scan
description: >-
  A 10 um triangle scan at 10 Hz and 100 Hz line rates on the stage chain: NSC
  (20 kHz, estimated velocity, design model fitted to the chain) and the tuned
  pid_aw of hifi_table1, tracking error over the linear part of each line.

plant:
  type: stage_chain
  u_bar: "12.5 um"
  amplifier: {gain: 10, bandwidth: "4.97 kHz", current_limit: "0.3 A", capacitance: "3 uF",
              v_min: "-20 V", v_max: "120 V"}
  pzt: {d: "0.28 um/V", alpha: 0.32, beta: "0.01 1/V", gamma: "0.005 1/V", n: 1}
  sensor: {bandwidth: "4.97 kHz", noise: "4.7 nm", adc_bits: 16}
  dac: {bits: 16, delay_samples: 1}
  inner_loop: {type: integral_notch}

controllers:
  - name: nsc
    type: nsc
    timing: sampled
    state_source: estimated
    velocity_filter: "2 kHz"
    design_model: {fit: plant}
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
    timing: sampled

cases:
  - name: scan_10Hz
    type: triangle
    amplitude: "10 um"         # the scan goes 0 -> 10 um -> 0 on each line
    line_rate: "10 Hz"         # a line = a trace and a retrace, 50 ms each
    lines: 1
    turnaround: 0.1            # left out of the error at each end of a trace/retrace
  - name: scan_100Hz
    type: triangle
    amplitude: "10 um"
    line_rate: "100 Hz"        # 5 ms trace, 5 ms retrace
    lines: 4                   # 40 ms of the 100 ms run; r = 0 after the last line

duration: "100 ms"
sampling:
  rate: "20 kHz"
solver:
  type: odeint
  rtol: 1e-6
  atol_scale: 1e-6
output:
  file: results/raster_scan.h5
  grid: "50 us"
metrics:
  settle_band: "30 nm"
comparison:
  baseline: pid_aw
seed: 1
