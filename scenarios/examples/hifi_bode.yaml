# The frequency response of the precompensated stage chain, for `pztsim bode`:
# linearised at rest and swept with the nonlinear models, beside the paper's
# plant (1) (bode.reference: plant1) -- the equivalent of the paper's Fig. 2.
#   pztsim bode scenarios/examples/hifi_bode.yaml
# writes results/hifi_bode_bode.h5 (output.file, results/hifi_bode.h5 by default,
# is the run file of `pztsim run`; bode adds _bode) with /bode/linearized,
# /bode/sweep and /bode/model1 (f in Hz, mag_db, phase_deg), and
# results/hifi_bode_bode.png. The input is the inner loop's position command r
# (after the DAC), the output the sensor's analog signal (before the ADC, where the
# noise is added).
name: hifi_bode
description: Frequency response of the compensated stage chain against model (1)
plant:
  type: stage_chain
controllers:           # not used by pztsim bode; `pztsim run` runs this one
  - name: open_loop
    type: open_loop
    input: position
    sine: {offset: "0 nm", amplitude: "100 nm", frequency: "100 Hz"}
cases:
  - name: sine_100hz
duration: "20 ms"
bode:
  f_min: "1 Hz"
  f_max: "5 kHz"
  points: 300
  sweep: true
  sweep_points: 25
  sweep_f_max: "2 kHz"
  amplitude: "100 nm"    # small: the Bouc-Wen loop stays near h = 0
  settle_periods: 3
  settle_time: "20 ms"
  measure_periods: 3
  samples_per_period: 64
  reference: plant1      # compare with and draw the paper's plant (1) beside the chain (Fig. 2); default none
solver:
  rtol: 1e-8
  atol_scale: 1e-8
