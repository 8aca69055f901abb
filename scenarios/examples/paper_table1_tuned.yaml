# Table 1 of Zheng & Fu, "Nested Switching Control Design for Fast PZT Actuated
# Nanopositioning" (IFAC 2011) on the design model (35), as in paper_table1.yaml,
# but with EVERY controller tuned by `pztsim tune` under the same rule, so that
# the comparison is between equally tuned controllers (docs/reproduction.md
# section 1, "A fair Table 1"; docs/tuning.md).
#
# The rule of this file is rule B of that section: each controller's free
# parameters (the type's default box) minimise the total settling time over the
# eight steps with an overshoot of at most 2 % in every step (the NSC of
# paper_table1.yaml overshoots 1.9 %), saturation allowed, the loop stable:
#   tune.constraints.overshoot: "2 %"
# Rule B is taken as the main comparison because it lets every controller use
# the whole input range (the NSC and the LQ gain are saturating designs; rule A,
# no_saturation, would forbid what they are designed for) while bounding the
# overshoot that a free search otherwise trades for speed (rule C: 5.9 % for the
# NSC, 10.7 % for pid_aw). Each value below was written by
#   pztsim tune scenarios/examples/paper_table1.yaml --controller NAME \
#       --set 'tune.constraints.overshoot=2 %' --set tune.search.seed=SEED -o OUT.yaml
# with NAME and SEED given at each controller (default search: crs 6000 + sbplx
# 1500 evaluations). The tune: section at the end repeats the rule, so that
#   pztsim tune scenarios/examples/paper_table1_tuned.yaml --controller NAME
# (with --set tune.search.seed=SEED) reproduces each value.
#
# Copy this file to start a scenario of your own. The format is described in
# docs/scenario-format.md; `pztsim list` prints every key with its unit, default
# and rule. A quantity is a plain number in SI units (m, s, Hz, rad/s) or a string
# "VALUE UNIT" such as "500 nm", "12.5 um", "20 kHz", "300 Hz". Any key can be
# overridden on the command line, e.g.  --set controllers[0].zeta=0.8
name: paper_table1_tuned
description: >-
  Table 1 of Zheng & Fu (2011) on model (35) with the input saturated at
  +-12.5 um: NSC, a PID of the type of (53), the level-0 LQ gain alone and a PID
  with anti-windup, each tuned by pztsim tune for the least total settling time
  with an overshoot of at most 2 % (saturation allowed).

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
  # (36)-(38); they must satisfy (39) omega > sqrt(|a1|) and (40).
  # Tuned (rule B): --controller nsc, seed 0; the file's 300 Hz, 0.785 gave a
  # total of 21.43 ms, the tuned point 12.05 ms (2.00 % overshoot: the
  # constraint is active; it switches levels at every step from 500 nm). The
  # point lies within (39) and (40).
  - name: nsc
    type: nsc
    timing: continuous        # continuous | sampled (at sampling.rate)
    state_source: exact       # exact | estimated (filtered backward difference)
    omega: "5048.17 rad/s"    # 803.4 Hz
    zeta: 0.780612
    switching: latch_inward   # latch_inward | hysteresis

  # A PID of the type of (53), u = (kp + ki/s + kd s/(tf s + 1)) (r - y), no
  # anti-windup. The printed gains of (53) (kp 0.42, ki 17.5 1/s, kd 7e-5 s,
  # tf 6.36e-5 s, in paper_table1.yaml) settle in none of the runs; these are
  # tuned (rule B): --controller pid53, seed 2 (the best of
  # seeds 0-4: 28.79, 24.11, 23.65, 25.60, 36.90 ms). Total 23.65 ms, 0.30 %
  # overshoot; it reaches the clip only at 10 um (0.57 ms).
  - name: pid53
    type: pid
    kp: 0.903416
    ki: "734.65 1/s"
    kd: "0.000276708 s"
    tf: "0.00108209 s"
    timing: continuous

  # The level-0 LQ gain K_0 of the same design alone: no switching.
  # Tuned (rule B): --controller lq, seed 0; 21.49 ms at 300 Hz, 0.785, tuned
  # 9.607 ms (0.81 % overshoot: the constraint is not active, and the free
  # search of rule C finds the same point). Within (39) and (40).
  - name: lq
    type: lq
    omega: "5597.21 rad/s"    # 890.8 Hz
    zeta: 0.83752

  # A PID with back-calculation anti-windup, the baseline of the comparison.
  - name: pid_aw
    type: pid_aw
    anti_windup: back_calculation   # back_calculation | conditional | clamping
    # Tuned (rule B): --controller pid_aw, seed 4 (the best of
    # seeds 0-4: 18.27, 12.95, 24.44, 12.95, 12.39 ms). Total 12.39 ms, 2.00 %
    # overshoot (the constraint is active); kp sits at the top of its box (10).
    # The command saturates at every step (4 us on the clip at 50 nm, 1.97 ms
    # at 10 um), so the anti-windup acts. paper_table1.yaml keeps the gains of the retired random
    # search (no saturation, 33.18 ms).
    kp: 9.9981
    ki: "4966.34 1/s"
    kd: "0.00296976 s"
    tf: "3.72237e-06 s"
    tt: "0.00175344 s"       # tracking time constant of the back-calculation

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

solver:
  type: cvode
  rtol: 1e-10
  atol_scale: 1e-9          # atol = 1e-9 x typical magnitude: 1 fm on position, 10 pm/s on velocity

output:
  file: results/paper_table1_tuned.h5
  grid: "10 us"

metrics:
  settle_band: "30 nm"      # settled once |y - r| <= 30 nm for good (the paper's band)

comparison:
  baseline: pid_aw          # improvements in the table are relative to this controller

# What `pztsim tune` does with this file (docs/tuning.md). Every key is optional
# and shown here with the rule of this file; the run command ignores the section.
tune:
  controller: pid_aw        # the controller tuned; --controller NAME overrides
  objective: total          # total | mean | worst | iae | p95: the sum of the settling times (an
                            # unsettled case costs >= duration, a failed one 11 x duration)
  # parameters:             # default: the type's own box, e.g. for pid_aw kp [0.01, 10],
  #   - {key: kp, low: 0.01, high: 10, scale: log}   # ki [10, 1e5] 1/s, kd [1e-7, 1e-2] s,
  #   - {key: ki, low: "10 1/s", high: "1e5 1/s"}    # tf [1e-6, 1e-2] s, tt [1e-5, 1e-2] s;
  #                                                  # nsc/lq omega [50, 2000] Hz, zeta [0.5, 1]
  constraints:
    no_saturation: false    # rule A sets true: the command never reaches +-u_bar, no clip active
    overshoot: "2 %"        # rule B; rule C leaves it out (no limit)
    stable: true            # a PID's loop on the plant linearised at rest is stable
    # command_rate: "1e4 m/s"   # the largest peak command rate (none by default)
  search:
    global: crs             # crs (seeded) | direct (DIRECT-L) | none
    local: sbplx            # sbplx | neldermead | cobyla | none, from up to 3 starts
    evaluations: 6000       # the global budget (default)
    local_evaluations: 1500 # the local budget (default)
    seed: 4                 # crs's seed: 4 gives the pid_aw above (nsc, lq: 0; pid53: 2)
