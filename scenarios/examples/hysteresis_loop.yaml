# Hysteresis of the stage chain at 1 Hz, open loop and with the inner loop closed.
#   open_loop:  the amplifier input driven by a full-range sine (-1.9 ... 11.9 V, so
#               the amplifier output spans -19 ... 119 V inside its -20 ... 120 V range);
#               the loop is y against v_amp.
#   inner_loop: the precompensated stage driven by a position command r over 95 % of
#               the stroke that drive reaches; the loop is y against r.
# Both are measured over the last of two periods (attribute loop_width_ratio).
name: hysteresis_loop
description: Open-loop and inner-loop hysteresis of the PZT stage chain, 1 Hz full-range sine
plant:
  type: stage_chain
  rest: 0 V            # switched on at 0 V on the virgin curve: the sines below start there
  sensor: {noise: 0 m}
controllers:
  - name: open_loop
    type: open_loop
    input: amplifier
    sine: {offset: 5 V, amplitude: 6.9 V, frequency: 1 Hz}
  - name: inner_loop
    type: open_loop
    input: position
    sine: {offset: 13.94 um, amplitude: 14.12 um, frequency: 1 Hz}
cases:
  - name: sine_1hz
duration: 2 s
output:
  grid: 100 us
solver:
  rtol: 1e-8
  atol_scale: 1e-8
