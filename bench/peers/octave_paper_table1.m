1;  # a script file (octave-cli runs it), not a function file
## The paper's Table 1 (scenarios/examples/paper_table1.yaml) written as a GNU
## Octave user would write it, the peer of bench/peers/scipy_paper_table1.py:
##
##   octave-cli bench/peers/octave_paper_table1.m PZTSIM [--repeat 5]
##       [--out FILE.h5] [--check PZTSIM_RUN.csv] [--json FILE.json]
##
## PZTSIM is the pztsim binary; `PZTSIM design SCENARIO --json` gives, per
## controller and case, omega, zeta, r, the levels' rho and the initial level.
## H, u_s_bar, Q and every level's P, K and mu are computed here (care() of the
## control package) and checked against the same JSON (K, P, mu to 1e-6
## relative; a difference is an error, exit 2). The loop is simulated with ode45
## from event to event, the traces are saved with `save -hdf5`, the in-process wall time of the whole table (Octave's
## start, `pkg load control`, the design call and the care() designs excluded;
## the simulations and the save included, as in the SciPy peer) is printed as the
## median of --repeat runs. --check compares every settling time with pztsim's
## (the CSV that `pztsim run SCENARIO -o X.h5` writes beside X.h5) and exits 1
## beyond 1 % relative, or when only one of the two settles. --json writes the
## numbers for the speed comparison. Installed by `bash tools/install-deps.sh bench`.
##
## ---------------------------------------------------------------- the equations
## Model (35) in positive-gain form, the input saturated at +-ubar:
##   x' = A x + Bt sigma_p(u),  A = [0 1; a1 a2],  Bt = [0; bt],  y = x(1),
##   sigma_p(u) = sign(u) min(ubar, |u|),
##   a1 = -1.1109e6 1/s^2, a2 = -1.9227e3 1/s, bt = 1.1409e6 1/s^2, ubar = 12.5 um.
##
## NSC and LQ (docs/theory.md). For a step r: H = -a1/bt (the DC inverse,
## -(C A^-1 Bt)^-1), x_r = [r; 0], e = x - x_r, u_s_bar = ubar - |H r| and
## B = Bt u_s_bar (the unit-saturation form). Per level i with over-saturation
## rho_i (rho_0 = 0), kappa1 = (2 + rho)/(2 (1 + rho)), kappa0 = rho/(2 + rho):
##   A' P + P A + Q - P B (r/(1 - kappa0^2))^-1 B' P = 0      (21)  care(), scaled
##   K = -B' P / (kappa1 r)                                   (23)
##   mu = r / ((1 - kappa0) sqrt(B' P B))                     (24)
##   X_i = {e : e' P_i e <= mu_i^2}                           (20)
## Q = diag(q1, q2) from the scenario's omega and zeta (36)-(38), with b = bt u_s_bar:
##   q1 = (omega^4 - a1^2)/b^2,  q2 = (4 zeta^2 omega^2 - 2 omega^2 - 2 a1 - a2^2)/b^2.
## The command on level i: u = u_s_bar sat(K_i e) + H r (sat: unit saturation),
## which never exceeds ubar, so sigma_p is the identity for these two.
## Switching (latch_inward): the level starts at the design's initial level; when
## e enters X_j (j below the current level: g_j = e' P_j e - mu_j^2 falls through
## 0), the level becomes the innermost set that holds e, and never moves out.
## The LQ controller is level 0 alone.
##
## The PIDs, states z = [x; x'; I; w] (I the integral, w the derivative filter):
##   e = r - x,  u = kp e + ki I + (kd/tf) (e - w),   w' = (e - w)/tf,
##   I' = e (pid53)  or  I' = e + (sigma_p(u) - u)/(ki tt) (pid_aw, back-calculation),
##   x'' = a1 x + a2 x' + bt sigma_p(u).
##
## The modes. In a mode (NSC/LQ: level i and unit-saturation region s in {-1,0,1};
## PID: the region s of sigma_p) the loop is affine, z' = M z + c, and ode45
## integrates it up to the first event, which ends the segment; the mode is switched
## there and ode45 restarts (the SciPy peer's scheme). Events: the guards g_j above;
## the corners of the active saturation, offset by delta = 1e-9 into the region the
## segment leaves (from the linear region out through +-(1 + delta), from a limit
## back in through +-(1 - delta)), so that a segment that starts on a corner does not
## start on its own event; for the NSC/LQ in K_i e, for the PIDs in u/ubar.
##
## ---------------------------------------------------------------- Octave's ode45
## Octave 7's ode45 (integrate_adaptive, ode_event_handler) locates an event by
## LINEAR interpolation of the time and of the state between two steps, and with an
## output-time vector (more than two times) it calls the event function at those
## output times only. It also ignores the terminal flag of an event found in the first
## step, and reports only the lowest-numbered of several events found in one step.
## (Taken as ode45 gives them, these lose the NSC's saturation corner at
## 0.42448 ms on the 5 um step, 1 us before its guard in the same step, and put
## the guards 5e-8 to 1.6e-7 s late; the settling times then still agree with
## pztsim's to 2e-5 relative, against 7e-7 with the refinement below.)
## So each segment is integrated over [t0, T_END] (events checked at every step,
## the steps returned), and then:
##  - the first event reported (time and index) is taken, the steps after it dropped
##    (whether ode45 stopped there or not);
##  - the event time is refined by Newton's method on g(z(t)), z(t) by a one-step
##    ode45 from the last step before it (g' = grad g . (M z + c); the last, small
##    correction by a Taylor step), and any other
##    event that fired before the refined time in that step is refined and taken
##    if earlier;
##  - the 10 us output grid is filled by cubic Hermite interpolation between the
##    steps (values and slopes M z + c at the steps), an O(h^4) interpolant.
## Tolerances as the scenario: RelTol 1e-10, AbsTol 1e-9 x typical magnitude
## (1 um, 1 cm/s; the PIDs' I 1 nm s, w 1 um).
##
## Exit status: 0 done (and checked, with --check); 1 a settling time differs;
## 2 a usage, design or solver error (the message says which).
##
## Settling time (as the SciPy peer): the last time |y - r| leaves the 30 nm band
## on the output grid, by linear interpolation; NaN when the run ends outside it.

## ------------------------------------------------------------------ constants

function c = consts ()
  c.a1 = -1.1109e6; c.a2 = -1.9227e3; c.bt = 1.1409e6; c.ubar = 12.5e-6;
  c.A = [0 1; c.a1 c.a2]; c.Bt = [0; c.bt];
  c.t_end = 10e-3; c.grid = 10e-6; c.band = 30e-9;
  c.rtol = 1e-10;
  c.typical = [1e-6; 1e-2];                        # 1 um, 1 cm/s
  c.atol_x = 1e-9 * c.typical;
  c.atol_pid = [c.atol_x; 1e-9 * 1e-9; 1e-9 * 1e-6]; # I: 1 nm s, w: 1 um
  c.delta = 1e-9;
  c.pid53 = struct ("kp", 0.42, "ki", 17.5, "kd", 7e-5, "tf", 6.36e-5, "tt", NaN);
  c.pidaw = struct ("kp", 0.5184, "ki", 483.4, "kd", 1.091e-5, "tf", 5.011e-5, ...
                    "tt", 2.722e-3);
endfunction

## ------------------------------------------------------------------ the designs

function d = design_from_json (j, c)
  ## One NSC or LQ design: H, u_s_bar, Q and, per level, P (care), K, mu; each
  ## checked against pztsim's numbers (K to 1e-6 relative, as the brief of the peer).
  r = j.step;
  d.controller = j.controller; d.case = j.("case"); d.r = r;
  d.H = -c.a1 / c.bt;
  d.us = c.ubar - abs (d.H * r);
  b = c.bt * d.us;
  Q = diag ([(j.omega^4 - c.a1^2) / b^2, ...
             (4 * j.zeta^2 * j.omega^2 - 2 * j.omega^2 - 2 * c.a1 - c.a2^2) / b^2]);
  check_rel (d.H, j.H, 1e-12, "H", j);
  check_rel (d.us, j.u_s_bar, 1e-12, "u_s_bar", j);
  check_rel (Q, j.Q, 1e-9, "Q", j);
  B = c.Bt * d.us;
  lv = j.levels;
  if (iscell (lv)) lv = [lv{:}]; endif
  n = numel (lv);
  d.P = cell (1, n); d.K = zeros (n, 2); d.mu = zeros (1, n);
  for i = 1:n
    rho = lv(i).rho;
    kappa1 = (2 + rho) / (2 * (1 + rho));
    kappa0 = rho / (2 + rho);
    R = j.r / (1 - kappa0^2);
    ## (21) by care() on the state scaled to its typical magnitudes, xs = S x: on
    ## the SI model (entries from 1 to 1e6, Q from 1e3 to 1e11) care() returns a P
    ## whose Riccati residual is 2e-5 and a K 1.2e-5 off; scaled, both are ~1e-13.
    S = diag (1 ./ c.typical);
    Ps = care (S * c.A / S, S * B, S' \ Q / S, R);
    P = S' * Ps * S;
    res = norm (c.A' * P + P * c.A + Q - P * B * (B' * P) / R) / norm (Q);
    if (! (res <= 1e-9))
      error ("octave_paper_table1: care() on level %d of %s on %s: relative Riccati residual %.3g > 1e-9",
             i - 1, j.controller, j.("case"), res);
    endif
    d.P{i} = P;
    d.K(i, :) = -(B' * P) / (kappa1 * j.r);               # (23)
    d.mu(i) = j.r / ((1 - kappa0) * sqrt (B' * P * B));    # (24)
    what = sprintf ("level %d", i - 1);
    check_rel (d.K(i, :), lv(i).K(:)', 1e-6, ["K of " what], j);
    check_rel (P, lv(i).P, 1e-6, ["P of " what], j);
    check_rel (d.mu(i), lv(i).mu, 1e-6, ["mu of " what], j);
  endfor
  d.level0 = j.initial_level + 1;                           # 1-based
endfunction

function check_rel (mine, theirs, tol, what, j)
  err = max (abs (mine(:) - theirs(:))) / max (abs (theirs(:)));
  if (! (err <= tol))
    error ("octave_paper_table1: %s of %s on %s: care()/formula gives %s, pztsim design %s (relative difference %.3g > %.0g)",
           what, j.controller, j.("case"), mat2str (mine, 10), mat2str (theirs, 10), err, tol);
  endif
endfunction

## ------------------------------------------------------------------ one run

function tr = simulate (m, z0, c)
  ## Event to event with ode45. m holds the loop as callbacks on the mode:
  ##   [M, cc] = m.affine (mode)       z' = M z + cc in that mode
  ##   [Gq, Gl, g0, dir] = m.events (mode)   g_k(z) = z' Gq{k} z + Gl(k,:) z + g0(k)
  ##   mode = m.next (mode, k, z)      the mode after event k at z
  ##   u = m.output (mode, Z)          the plant input on the columns of Z
  grid = (0:round (c.t_end / c.grid)) * c.grid;
  t0 = 0; z = z0(:); mode = m.mode0;
  T = []; Y = []; U = []; L = []; TE = [];
  while (t0 < c.t_end * (1 - 1e-12))
    [M, cc] = m.affine (mode);
    f = @(t, zz) M * zz + cc;
    [Gq, Gl, g0, dir] = m.events (mode);
    gfun = @(zz) evalg (Gq, Gl, g0, zz);
    opts = odeset ("RelTol", c.rtol, "AbsTol", m.atol, ...
                   "Events", @(t, zz) deal (gfun (zz), true (size (g0)), dir));
    [ts, zs, te, ~, ie] = ode45 (f, [t0 c.t_end], z, opts);
    ended = isempty (te);
    if (! ended)
      ## The first event in time (ode45 lists them in order; take the least anyway).
      [te1, q] = min (te); k1 = ie(q);
      kk = find (ts < te1, 1, "last");      # the last step before the event
      if (isempty (kk))
        error ("octave_paper_table1: ode45 reported event %d at t = %.9g s, not after the segment's start",
               k1, te1);
      endif
      ts = ts(1:kk); zs = zs(1:kk, :);
      [tev, zev, kev] = refine_event (f, M, cc, Gq, Gl, g0, dir, ts(kk), zs(kk, :)', ...
                                      te1 - ts(kk), k1, m.atol, c);
      ts(end + 1) = tev; zs(end + 1, :) = zev';
      sel = grid >= t0 & grid < tev;
    else
      sel = grid >= t0 & grid <= c.t_end;
    endif
    tg = grid(sel);
    zg = hermite (ts, zs, f, tg);
    T = [T, tg]; Y = [Y, zg(1, :)]; U = [U, m.output(mode, zg)];
    L = [L, repmat(m.level_of (mode), 1, numel (tg))];
    if (ended)
      break;
    endif
    TE(end + 1) = tev;
    t0 = tev; z = zev;
    mode = m.next (mode, kev, z);
  endwhile
  tr = struct ("t", T(:), "y", Y(:), "u", U(:), "level", L(:), "t_events", TE(:));
endfunction

function g = evalg (Gq, Gl, g0, z)
  g = Gl * z + g0;
  for k = 1:numel (Gq)
    if (! isempty (Gq{k}))
      g(k) += z' * Gq{k} * z;
    endif
  endfor
endfunction

function dg = evaldg (Gq, Gl, k, z, zdot)
  ## d/dt g_k(z(t)) = (2 Gq z + Gl') . z'
  gr = Gl(k, :)';
  if (! isempty (Gq{k}))
    gr += 2 * Gq{k} * z;
  endif
  dg = gr' * zdot;
endfunction

function [tev, zev, kev] = refine_event (f, M, cc, Gq, Gl, g0, dir, tk, zk, tau0, k1, atol, c)
  ## Newton on tau -> g_k(z(tk + tau)), z by one ode45 step from the accurate
  ## step point (tk, zk); tau0 is ode45's linear estimate.
  g_at = @(zz) evalg (Gq, Gl, g0, zz);
  gk0 = g_at (zk);
  [tau, zt] = newton (f, M, cc, Gq, Gl, g0, k1, tk, zk, tau0, atol, c);
  kev = k1;
  ## Another event that fired earlier in the same step (ode45 reports the
  ## lowest-numbered one only): refine it from its linear estimate, take the earliest.
  gt = g_at (zt);
  for k = 1:numel (g0)
    if (k != k1 && sign (gk0(k)) != sign (gt(k)) && (dir(k) == 0 || dir(k) == sign (gt(k))))
      tk0 = tau * gk0(k) / (gk0(k) - gt(k));
      [tau2, z2] = newton (f, M, cc, Gq, Gl, g0, k, tk, zk, tk0, atol, c);
      if (tau2 < tau)
        tau = tau2; zt = z2; kev = k;
      endif
    endif
  endfor
  tev = tk + tau; zev = zt;
endfunction

function [tau, zt] = newton (f, M, cc, Gq, Gl, g0, k, tk, zk, tau, atol, c)
  ## Once a correction dtau is so small that the Taylor step z + dtau z' is exact
  ## to a tenth of atol (1/2 dtau^2 |z''| <= atol/10, z'' = M z'), it is taken
  ## instead of one more flow.
  zt = flow (f, tk, zk, tau, atol, c);
  for it = 1:20
    gv = evalg (Gq, Gl, g0, zt);
    zdot = M * zt + cc;
    dtau = -gv(k) / evaldg (Gq, Gl, k, zt, zdot);
    tau += dtau;
    if (! (tau > 0))
      error ("octave_paper_table1: the refinement of event %d at t = %.9g s left the step (tau = %g)",
             k, tk, tau);
    endif
    if (all (0.5 * dtau^2 * abs (M * zdot) <= 0.1 * atol(:)))
      zt += dtau * zdot;
      return;
    endif
    zt = flow (f, tk, zk, tau, atol, c);
  endfor
  error ("octave_paper_table1: Newton did not converge on event %d at t = %.9g s", k, tk);
endfunction

function z = flow (f, tk, zk, tau, atol, c)
  ## The state at tk + tau by ode45 in one step (tau is within the step ode45
  ## took from tk to tolerance; MaxStep stops the default 1/10 of the span).
  opts = odeset ("RelTol", c.rtol, "AbsTol", atol, "InitialStep", tau, "MaxStep", tau);
  [~, zz] = ode45 (f, [tk, tk + tau], zk, opts);
  z = zz(end, :)';
endfunction

function zg = hermite (ts, zs, f, tg)
  ## Cubic Hermite interpolation of the steps (ts, zs) at the times tg, the slopes
  ## from the right-hand side.
  n = numel (ts);
  zg = zeros (columns (zs), numel (tg));
  if (isempty (tg)) return; endif
  Z = zs';
  F = f (0, Z);     # affine and autonomous: all the slopes at once
  if (n == 1)
    zg = repmat (Z(:, 1), 1, numel (tg));
    return;
  endif
  i = min (max (lookup (ts, tg), 1), n - 1);
  h = (ts(i + 1) - ts(i))';
  s = (tg - ts(i)') ./ h;
  h00 = 2 * s.^3 - 3 * s.^2 + 1; h10 = s.^3 - 2 * s.^2 + s;
  h01 = -2 * s.^3 + 3 * s.^2;   h11 = s.^3 - s.^2;
  zg = Z(:, i) .* h00 + F(:, i) .* (h10 .* h) + Z(:, i + 1) .* h01 + F(:, i + 1) .* (h11 .* h);
endfunction

## ------------------------------------------------------------------ the loops

function s = region (v, lim)
  s = (v >= lim) - (v <= -lim);
endfunction

function [Gq, Gl, g0, dir] = corner_events (s, Gl1, g01, delta)
  ## The corners of a unit saturation of v = Gl1 z + g01 ending a segment in region s.
  if (s == 0)
    Gl = [Gl1; Gl1]; g0 = [g01 - (1 + delta); g01 + (1 + delta)]; dir = [1; -1];
  else
    Gl = Gl1; g0 = g01 - s * (1 - delta); dir = -s;
  endif
  Gq = cell (rows (Gl), 1);
endfunction

function m = nsc_loop (d, c)
  ## mode = [level; s]
  xr = [d.r; 0];
  m.atol = c.atol_x;
  v0 = d.K(d.level0, :) * (-xr);
  m.mode0 = [d.level0; region(v0, 1)];
  m.affine = @(mode) nsc_affine (d, c, xr, mode);
  m.events = @(mode) nsc_events (d, c, xr, mode);
  m.next = @(mode, k, z) nsc_next (d, xr, mode, k, z);
  m.output = @(mode, Z) nsc_output (d, c, xr, mode, Z);
  m.level_of = @(mode) mode(1) - 1;
endfunction

function [M, cc] = nsc_affine (d, c, xr, mode)
  K = d.K(mode(1), :); s = mode(2);
  if (s == 0)       # u = us K (z - xr) + H r
    M = c.A + c.Bt * d.us * K; cc = c.Bt * (d.H * d.r - d.us * K * xr);
  else              # u = us s + H r
    M = c.A; cc = c.Bt * (d.us * s + d.H * d.r);
  endif
endfunction

function [Gq, Gl, g0, dir] = nsc_events (d, c, xr, mode)
  lvl = mode(1);
  K = d.K(lvl, :);
  [Gq, Gl, g0, dir] = corner_events (mode(2), K, -K * xr, c.delta);
  ## Guards first (their index is the level they enter): (z-xr)' P (z-xr) - mu^2.
  ng = lvl - 1;
  Gqg = cell (ng, 1); Glg = zeros (ng, 2); g0g = zeros (ng, 1);
  for j = 1:ng
    P = d.P{j};
    Gqg{j} = P; Glg(j, :) = -2 * xr' * P; g0g(j) = xr' * P * xr - d.mu(j)^2;
  endfor
  Gq = [Gqg; Gq]; Gl = [Glg; Gl]; g0 = [g0g; g0]; dir = [-ones(ng, 1); dir];
endfunction

function mode = nsc_next (d, xr, mode, k, z)
  e = z - xr;
  lvl = mode(1);
  if (k < lvl)      # entered X_k: latch to the innermost set holding e
    new = k;
    for j = 1:k - 1
      if (e' * d.P{j} * e <= d.mu(j)^2)
        new = j; break;
      endif
    endfor
    mode = [new; region(d.K(new, :) * e, 1)];
  else              # a corner of the unit saturation: into or out of it
    v = d.K(lvl, :) * e;
    if (mode(2) == 0)
      mode(2) = sign (v);
    else
      mode(2) = 0;
    endif
  endif
endfunction

function u = nsc_output (d, c, xr, mode, Z)
  s = mode(2);
  if (s == 0)
    u = d.us * (d.K(mode(1), :) * (Z - xr)) + d.H * d.r;
  else
    u = repmat (d.us * s + d.H * d.r, 1, columns (Z));
  endif
  u = min (max (u, -c.ubar), c.ubar);
endfunction

function m = pid_loop (g, r, aw, c)
  ## u = cu z + du;  mode = s (region of sigma_p)
  cu = [-(g.kp + g.kd / g.tf), 0, g.ki, -g.kd / g.tf];
  du = (g.kp + g.kd / g.tf) * r;
  m.atol = c.atol_pid;
  m.mode0 = region (du, c.ubar);
  m.affine = @(s) pid_affine (g, r, aw, c, cu, du, s);
  m.events = @(s) corner_events (s, cu / c.ubar, du / c.ubar, c.delta);
  m.next = @(s, k, z) (s == 0) * sign (cu * z + du);
  m.output = @(s, Z) pid_output (c, cu, du, s, Z);
  m.level_of = @(s) 0;
endfunction

function [M, cc] = pid_affine (g, r, aw, c, cu, du, s)
  ## z = [x; x'; I; w], e = r - x
  M = [0, 1, 0, 0;
       c.a1, c.a2, 0, 0;
       -1, 0, 0, 0;
       -1 / g.tf, 0, 0, -1 / g.tf];
  cc = [0; 0; r; r / g.tf];
  if (s == 0)                  # sigma_p(u) = u
    M(2, :) += c.bt * cu; cc(2) += c.bt * du;
  else                         # sigma_p(u) = ubar s
    cc(2) += c.bt * c.ubar * s;
    if (aw)                    # I' += (ubar s - u)/(ki tt)
      M(3, :) -= cu / (g.ki * g.tt); cc(3) += (c.ubar * s - du) / (g.ki * g.tt);
    endif
  endif
endfunction

function u = pid_output (c, cu, du, s, Z)
  if (s == 0)
    u = cu * Z + du;
  else
    u = repmat (c.ubar * s, 1, columns (Z));
  endif
endfunction

## ------------------------------------------------------------------ metrics, table

function ts = settling_time (t, y, r, band)
  e = abs (y - r) - band;
  if (e(end) > 0)
    ts = NaN; return;
  endif
  k = find (e > 0, 1, "last");
  if (isempty (k))
    ts = 0; return;
  endif
  ts = t(k) + (t(k + 1) - t(k)) * e(k) / (e(k) - e(k + 1));
endfunction

function runs = table1 (designs, steps, cases, c)
  runs = struct ("controller", {}, "case", {}, "step_m", {}, "t", {}, "y", {}, ...
                 "u", {}, "level", {}, "t_events", {});
  for i = 1:numel (designs)
    d = designs{i};
    tr = simulate (nsc_loop (d, c), [0; 0], c);
    runs(end + 1) = run_record (d.controller, d.case, d.r, tr);
  endfor
  for i = 1:numel (steps)
    tr = simulate (pid_loop (c.pid53, steps(i), false, c), zeros (4, 1), c);
    runs(end + 1) = run_record ("pid53", cases{i}, steps(i), tr);
    tr = simulate (pid_loop (c.pidaw, steps(i), true, c), zeros (4, 1), c);
    runs(end + 1) = run_record ("pid_aw", cases{i}, steps(i), tr);
  endfor
endfunction

function r = run_record (controller, casename, step, tr)
  r = struct ("controller", controller, "case", casename, "step_m", step, "t", tr.t, ...
              "y", tr.y, "u", tr.u, "level", tr.level, "t_events", tr.t_events);
endfunction

function ref = read_pztsim_csv (path)
  ## The settling times (s, NaN if not settled) of pztsim's CSV, by "controller/case".
  fid = fopen (path, "r");
  if (fid < 0)
    error ("octave_paper_table1: cannot open the pztsim CSV '%s'", path);
  endif
  head = strsplit (strtrim (fgetl (fid)), ",");
  col = @(name) find (strcmp (head, name));
  ic = col ("case"); ik = col ("controller"); is = col ("settled");
  it = col ("settling_time_ms"); ist = col ("status");
  if (isempty (ic) || isempty (ik) || isempty (is) || isempty (it) || isempty (ist))
    fclose (fid);
    error ("octave_paper_table1: '%s' is not a pztsim run CSV (needs case, controller, status, settled, settling_time_ms)", path);
  endif
  ref = struct ();
  ref.keys = {}; ref.ts = [];   # ts: s; NaN not settled; -Inf failed
  while (true)
    ln = fgetl (fid);
    if (! ischar (ln)) break; endif
    if (isempty (strtrim (ln))) continue; endif
    f = strsplit (ln, ",");   # the columns used come before any quoted text
    if (! strcmp (f{ist}, "ok"))
      v = -Inf;  # a failed run (or a missing one): matches nothing
    elseif (strcmp (f{is}, "1"))
      v = str2double (f{it}) * 1e-3;
    else
      v = NaN;
    endif
    ref.keys{end + 1} = [f{ik} "/" f{ic}];
    ref.ts(end + 1) = v;
  endwhile
  fclose (fid);
endfunction

function save_runs (out, runs)
  ## One field per run, r<NNN>_<controller>_<case>, each with t, y, u (s, m, m),
  ## level (the NSC's, 0 for the PIDs), t_events (the switching times: guards and
  ## corners), controller, case and step_m: `load FILE` in Octave, or with h5py
  ## runs/value/<run>/value/<field>/value.
  s = struct ();
  for k = 1:numel (runs)
    s.(sprintf ("r%03d_%s_%s", k - 1, runs(k).controller, runs(k).case)) = runs(k);
  endfor
  runs = s;
  save ("-hdf5", out, "runs");
endfunction

function s = fmt_ms (v)
  if (isnan (v)) s = "-"; else s = sprintf ("%.4f", v * 1e3); endif
endfunction

## ------------------------------------------------------------------ main

function rc = main (args)
  rc = 0;
  usage = "usage: octave-cli bench/peers/octave_paper_table1.m PZTSIM [--repeat N] [--out FILE.h5] [--check PZTSIM_RUN.csv] [--json FILE]";
  pztsim = ""; repeat = 5; out = "results/peer_octave_paper_table1.h5"; check = ""; jsonf = "";
  i = 1;
  while (i <= numel (args))
    a = args{i};
    if (any (strcmp (a, {"--repeat", "--out", "--check", "--json"})))
      if (i == numel (args))
        error ("octave_paper_table1: %s needs a value\n%s", a, usage);
      endif
      v = args{i + 1}; i += 2;
      switch (a)
        case "--repeat"
          repeat = str2double (v);
          if (! (repeat >= 1 && repeat == fix (repeat)))
            error ("octave_paper_table1: --repeat needs a positive integer, not '%s'", v);
          endif
        case "--out",   out = v;
        case "--check", check = v;
        case "--json",  jsonf = v;
      endswitch
    elseif (strncmp (a, "-", 1) || ! isempty (pztsim))
      error ("octave_paper_table1: unexpected argument '%s'\n%s", a, usage);
    else
      pztsim = a; i += 1;
    endif
  endwhile
  if (isempty (pztsim))
    error ("octave_paper_table1: the pztsim binary is missing\n%s", usage);
  endif

  ## The scenario, relative to the repository (this file is bench/peers/...).
  root = fileparts (fileparts (fileparts (mfilename ("fullpath"))));
  scenario = fullfile (root, "scenarios", "examples", "paper_table1.yaml");
  pkg load control
  c = consts ();
  [st, txt] = system (sprintf ('"%s" design "%s" --json', pztsim, scenario));
  if (st != 0)
    error ("octave_paper_table1: '%s design %s --json' failed (exit %d):\n%s", pztsim, scenario, st, txt);
  endif
  js = jsondecode (txt, "makeValidName", false);   # keep the key "case"
  jd = js.designs;
  if (! iscell (jd)) jd = num2cell (jd); endif
  designs = {};
  for k = 1:numel (jd)
    if (any (strcmp (jd{k}.controller, {"nsc", "lq"})))
      designs{end + 1} = design_from_json (jd{k}, c);
    endif
  endfor
  if (numel (designs) != 16)
    error ("octave_paper_table1: expected 16 NSC/LQ designs from pztsim design, got %d", numel (designs));
  endif
  steps = []; cases = {};
  for k = 1:numel (designs)
    if (! any (strcmp (cases, designs{k}.case)))
      cases{end + 1} = designs{k}.case; steps(end + 1) = designs{k}.r;
    endif
  endfor
  [steps, o] = sort (steps); cases = cases(o);

  if (! isempty (check))
    ref = read_pztsim_csv (check);   # before the runs: a bad path fails at once
  endif
  outdir = fileparts (out);
  if (! isempty (outdir) && ! exist (outdir, "dir"))
    mkdir (outdir);
  endif
  warning ("off", "integrate_adaptive:unexpected_termination");
  times = zeros (1, repeat); cpu = zeros (1, repeat);
  for k = 1:repeat
    t0 = tic (); c0 = cputime ();
    runs = table1 (designs, steps, cases, c);
    save_runs (out, runs);
    times(k) = toc (t0); cpu(k) = cputime () - c0;
  endfor
  nev = numel (vertcat (runs.t_events));
  printf ("octave %s ode45: %d runs (%d events), median %.3f s over %d (min %.3f s; CPU median %.3f s)\n", ...
          version (), numel (runs), nev, median (times), repeat, min (times), median (cpu));

  checked = ! isempty (check);
  maxrel = NaN; nok = 0;
  if (checked)
    bad = 0; maxrel = 0;
    for k = 1:numel (runs)
      rr = runs(k);
      mine = settling_time (rr.t, rr.y, rr.step_m, c.band);
      q = find (strcmp (ref.keys, [rr.controller "/" rr.case]));
      if (isempty (q))
        theirs = -Inf;
      else
        theirs = ref.ts(q(1));
      endif
      missing = isinf (theirs);
      if (missing)
        same = false;
      elseif (isnan (mine) && isnan (theirs))   # settled in neither
        same = true;
      elseif (isnan (mine) || isnan (theirs))
        same = false;
      else
        rel = abs (mine - theirs) / abs (theirs);
        maxrel = max (maxrel, rel);
        same = rel <= 0.01;
      endif
      bad += ! same; nok += same;
      printf ("%-7s %-13s octave %8s  pztsim %8s  %s\n", rr.controller, rr.case, fmt_ms (mine), ...
              ifelse_str (missing, "failed/missing", fmt_ms (theirs)), ifelse_str (same, "ok", "DIFFERS"));
    endfor
    printf ("settling times: %d of %d within 1 %% of pztsim's (max relative difference %.3g)\n", ...
            nok, numel (runs), maxrel);
    if (bad)
      rc = 1;
    endif
  endif
  if (! isempty (jsonf))
    j = struct ("peer", "octave-ode45", "workload", "paper_table1", "median_s", median (times), ...
                "times_s", times, "repeat", repeat, "runs", numel (runs), "checked", checked, ...
                "max_rel_settling_diff", maxrel, "octave_version", version (), ...
                "cpu_times_s", cpu);
    if (repeat == 1)   # a list, also of one
      j.times_s = {times}; j.cpu_times_s = {cpu};
    endif
    fid = fopen (jsonf, "w");
    if (fid < 0)
      error ("octave_paper_table1: cannot write '%s'", jsonf);
    endif
    fputs (fid, jsonencode (j)); fputs (fid, "\n");
    fclose (fid);
  endif
endfunction

function s = ifelse_str (c, a, b)
  if (c) s = a; else s = b; endif
endfunction

try
  exit (main (argv ()));
catch err
  fprintf (stderr, "%s\n", err.message);
  exit (2);
end_try_catch
