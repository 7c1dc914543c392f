//! The method-independent driver: output grid, root events, time events, limits.
//!
//! A solve is a sequence of *segments*. Each segment starts a fresh integrator (a
//! [`Stepper`]) at `(t, x)` and ends at `t_end` (done), at a time event or just past a
//! located root (restart), or with an error.

use std::time::Instant;

use super::counted::Counted;
use super::{
    ds, fixed, Method, OdeSystem, OutputSink, Solution, SolveError, SolverOptions, MAX_EVENT_BURST,
    STALL_FRACTION, STALL_STEPS,
};

/// One integrator instance, stepping forward from where it was started.
pub(crate) trait Stepper {
    /// Time of the last accepted step.
    fn t(&self) -> f64;
    /// State at [`Stepper::t`].
    fn x(&self, out: &mut [f64]);
    /// Take one accepted step that does not go past `stop`; returns `true` when the step
    /// landed exactly on `stop`.
    fn step(&mut self, stop: f64) -> Result<bool, SolveError>;
    /// Dense output within the last step.
    fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<(), SolveError>;
    /// (accepted steps, rejected steps, LU factorizations) since this stepper started.
    fn work(&self) -> (usize, usize, usize);
    /// Whether stepping may go on after landing on a stop time (an adaptive method with
    /// its own step-size control); a fixed-step scheme restarts its grid there instead.
    fn resumes_after_stop(&self) -> bool {
        false
    }
}

pub(crate) enum SegEnd {
    Done,
    Restart,
}

/// Everything that survives a restart.
pub(crate) struct Ctx<'c, 's, 'o> {
    pub c: &'c Counted<'s>,
    /// Where the output points go instead of [`Solution::t`]/[`Solution::x`], if anywhere.
    sink: Option<&'o mut dyn OutputSink>,
    /// Scratch for an interpolated output point.
    x_out: Vec<f64>,
    pub opts: &'c SolverOptions,
    pub t: f64,
    pub x: Vec<f64>,
    nr: usize,
    /// Output grid: points k = 0..=k_last are `t0 + k dt_out`, then `t_end`.
    k_next: usize,
    k_last: usize,
    time_events: Vec<f64>,
    te_next: usize,
    armed: Vec<bool>,
    gmax: Vec<f64>,
    burst: usize,
    last_event: f64,
    /// Start of the current stall window: (time, steps taken then).
    stall: (f64, usize),
    /// The window before it.
    stall_prev: (f64, usize),
    steps: usize,
    rejected: usize,
    lu: usize,
    started: Instant,
    // scratch
    g_prev: Vec<f64>,
    g_new: Vec<f64>,
    g_tmp: Vec<f64>,
    x_tmp: Vec<f64>,
    f_a: Vec<f64>,
    f_b: Vec<f64>,
    /// Roots that changed sign in the last step: (located time, bracket start, index).
    crossings: Vec<(f64, f64, usize)>,
}

pub(crate) fn run(
    sys: &dyn OdeSystem,
    pattern: Vec<(usize, usize)>,
    x0: &[f64],
    opts: &SolverOptions,
    method: Method,
    sol: &mut Solution,
    sink: Option<&mut dyn OutputSink>,
) {
    let c = Counted::new(sys, pattern);
    let n = c.n;
    let nr = sys.n_roots();
    let span = opts.t_end - opts.t0;
    let mut k_last = (span / opts.dt_out).floor() as usize;
    if opts.t0 + k_last as f64 * opts.dt_out >= opts.t_end - 1e-9 * opts.dt_out {
        k_last = k_last.saturating_sub(1);
    }
    let mut time_events: Vec<f64> = sys
        .time_events(opts.t0, opts.t_end)
        .into_iter()
        .filter(|te| te.is_finite() && *te > opts.t0 && *te < opts.t_end)
        .collect();
    time_events.sort_by(f64::total_cmp);
    time_events.dedup();
    let mut ctx = Ctx {
        c: &c,
        sink,
        x_out: vec![0.0; n],
        opts,
        t: opts.t0,
        x: x0.to_vec(),
        nr,
        k_next: 0,
        k_last,
        time_events,
        te_next: 0,
        armed: vec![true; nr],
        gmax: vec![0.0; nr],
        burst: 0,
        stall: (f64::NEG_INFINITY, 0),
        stall_prev: (f64::NEG_INFINITY, 0),
        last_event: f64::NEG_INFINITY,
        steps: 0,
        rejected: 0,
        lu: 0,
        started: Instant::now(),
        g_prev: vec![0.0; nr],
        g_new: vec![0.0; nr],
        g_tmp: vec![0.0; nr],
        x_tmp: vec![0.0; n],
        f_a: vec![0.0; n],
        f_b: vec![0.0; n],
        crossings: Vec::with_capacity(nr),
    };
    // output at t0
    if let Err(e) = record(&mut ctx.sink, sol, opts.t0, x0) {
        sol.error = Some(e);
        return;
    }
    ctx.k_next = 1;
    if n == 0 {
        // No state (a static valve bench, a signal chain without integrators): nothing to
        // integrate, the outputs are functions of time alone; each output point is exact.
        sol.error = stateless(&mut ctx, sol).err();
        sol.stats.rhs_evals = c.rhs_evals.get();
        return;
    }
    if nr > 0 {
        sys.roots(opts.t0, x0, &mut ctx.g_prev);
        for i in 0..nr {
            ctx.gmax[i] = ctx.g_prev[i].abs();
        }
    }
    let result = loop {
        let seg = match method {
            Method::FixedStep { scheme, h } => fixed::segment(&mut ctx, sol, scheme, h),
            m => ds::segment(&mut ctx, sol, m),
        };
        match seg {
            Ok(SegEnd::Done) => break Ok(()),
            Ok(SegEnd::Restart) => {
                sol.stats.restarts += 1;
                continue;
            }
            Err(e) => break Err(e),
        }
    };
    sol.stats.steps = ctx.steps;
    sol.stats.rejected_steps = ctx.rejected;
    sol.stats.lu_factorizations = ctx.lu;
    sol.stats.rhs_evals = c.rhs_evals.get();
    sol.stats.jac_evals = c.jac_evals.get();
    sol.stats.events = sol.events.len();
    if let Err(e) = result {
        sol.error = Some(explain(sys, &c, &ctx.x, ctx.t, e));
    }
}

/// A non-finite state or right-hand side, explained by the system when it can (which
/// element's law produced the first non-finite value, and from which inputs): evaluated
/// at the latest point where the right-hand side was non-finite, else at the last
/// accepted state.
fn explain(
    sys: &dyn OdeSystem,
    c: &Counted<'_>,
    x: &[f64],
    t_acc: f64,
    e: SolveError,
) -> SolveError {
    let SolveError::NonFinite { t, index } = e else {
        return e;
    };
    let bad = c.last_bad.borrow_mut().take();
    let (tb, xb) = bad.unwrap_or_else(|| (t_acc, x.to_vec()));
    match sys.explain_non_finite(tb, &xb, index) {
        Some(detail) => SolveError::NonFiniteSource {
            t,
            index,
            state: sys.state_name(index).unwrap_or_default(),
            detail,
        },
        None => SolveError::NonFinite { t, index },
    }
}

/// Keep one output point in `sol`, or hand it to the sink.
/// The output grid of a system with no state: every point recorded as it is, with the
/// interruption flag and the wall-clock limit checked as between steps.
fn stateless(ctx: &mut Ctx<'_, '_, '_>, sol: &mut Solution) -> Result<(), SolveError> {
    let mut k = ctx.k_next;
    while let Some(t) = ctx.out_time(k) {
        if let Some(c) = &ctx.opts.cancel {
            if c.load(std::sync::atomic::Ordering::Relaxed) {
                return Err(SolveError::Interrupted { t: ctx.t });
            }
        }
        if let Some(limit) = ctx.opts.wall_clock_limit {
            if ctx.started.elapsed() > limit {
                return Err(SolveError::WallClockLimit { t: ctx.t, limit });
            }
        }
        record(&mut ctx.sink, sol, t, &[])?;
        ctx.t = t;
        k += 1;
    }
    ctx.k_next = k;
    Ok(())
}

fn record(
    sink: &mut Option<&mut dyn OutputSink>,
    sol: &mut Solution,
    t: f64,
    x: &[f64],
) -> Result<(), SolveError> {
    match sink {
        Some(s) => s.point(t, x).map_err(|msg| SolveError::Output { t, msg }),
        None => {
            sol.t.push(t);
            sol.x.push(x.to_vec());
            Ok(())
        }
    }
}

impl Ctx<'_, '_, '_> {
    fn band(&self, i: usize) -> f64 {
        1e-8 * self.gmax[i].max(1e-6)
    }

    fn next_stop(&self) -> f64 {
        self.time_events
            .get(self.te_next)
            .copied()
            .unwrap_or(self.opts.t_end)
    }

    fn out_time(&self, k: usize) -> Option<f64> {
        if k <= self.k_last {
            Some(self.opts.t0 + k as f64 * self.opts.dt_out)
        } else if k == self.k_last + 1 {
            Some(self.opts.t_end)
        } else {
            None
        }
    }

    /// Emit the output points in (.., t_hi]; `x_hi` is the state at `t_hi`.
    fn emit(
        &mut self,
        st: &dyn Stepper,
        sol: &mut Solution,
        t_hi: f64,
        x_hi: &[f64],
    ) -> Result<(), SolveError> {
        while let Some(to) = self.out_time(self.k_next) {
            if to > t_hi {
                break;
            }
            if to == t_hi {
                record(&mut self.sink, sol, to, x_hi)?;
            } else {
                st.interpolate(to, &mut self.x_out)?;
                record(&mut self.sink, sol, to, &self.x_out)?;
            }
            self.k_next += 1;
        }
        Ok(())
    }

    /// Root `i` on the interpolant at time `t`.
    fn g_at(&mut self, st: &dyn Stepper, i: usize, t: f64) -> Result<f64, SolveError> {
        st.interpolate(t, &mut self.x_tmp)?;
        self.c.sys.roots(t, &self.x_tmp, &mut self.g_tmp);
        Ok(self.g_tmp[i])
    }

    /// Illinois regula falsi on `[a, b]` with `ga != 0` and `gb` of the other sign (or zero);
    /// returns the final bracket `(a, b)`: `b` is a point where the sign has changed.
    fn locate(
        &mut self,
        st: &dyn Stepper,
        i: usize,
        mut a: f64,
        mut ga: f64,
        mut b: f64,
        mut gb: f64,
    ) -> Result<(f64, f64), SolveError> {
        let tol = 1e-12 * a.abs().max(b.abs()).max(b - a).max(f64::MIN_POSITIVE);
        let mut side = 0i8;
        for it in 0..300 {
            if b - a <= tol {
                break;
            }
            let mut m = b - gb * (b - a) / (gb - ga);
            if !(m > a && m < b) || it % 6 == 5 {
                m = 0.5 * (a + b);
            }
            // keep a minimum progress so the bracket always shrinks
            let w = 0.25 * tol;
            m = m.clamp(a + w, b - w);
            if !(m > a && m < b) {
                break;
            }
            let gm = self.g_at(st, i, m)?;
            if !gm.is_finite() {
                return Err(SolveError::NonFinite { t: m, index: 0 });
            }
            if gm == 0.0 || (gm > 0.0) != (ga > 0.0) {
                b = m;
                gb = gm;
                if side == -1 {
                    ga *= 0.5;
                }
                side = -1;
            } else {
                a = m;
                ga = gm;
                if side == 1 {
                    gb *= 0.5;
                }
                side = 1;
            }
        }
        Ok((a, b))
    }

    /// Whether the right-hand side is continuous across a located root: evaluated on the
    /// interpolant at both ends `a < b` of the final bracket (about 1e-12 apart), every
    /// component changes by at most `1e-6` of its scale (the larger of its two values and
    /// its mean rate over the step, `|x_new - x_prev| / h`). A kink (`abs`, `min`, `max`,
    /// `clamp`, `sign(q) sqrt|q|`) passes and needs no restart: the step that crossed it
    /// was accepted by the error control. A jump (a relay, a `step`, an `if` with
    /// different branches) fails, and the integrator restarts there.
    fn continuous_across(
        &mut self,
        st: &dyn Stepper,
        a: f64,
        b: f64,
        h: f64,
        x_prev: &[f64],
        x_new: &[f64],
    ) -> Result<bool, SolveError> {
        let converged = b - a <= 1e-6 * h || b - a <= 4e-12 * a.abs().max(b.abs());
        if !converged {
            return Ok(false); // the bracket did not shrink: do not guess
        }
        st.interpolate(a, &mut self.x_tmp)?;
        self.c.rhs(a, &self.x_tmp, &mut self.f_a);
        st.interpolate(b, &mut self.x_tmp)?;
        self.c.rhs(b, &self.x_tmp, &mut self.f_b);
        Ok(self.probes_agree(h, x_prev, x_new))
    }

    /// The two right-hand sides in `f_a`, `f_b` agree: every component finite and within
    /// `1e-6` of its scale (the larger of the two values and the mean rate over the last
    /// step, `|x_new - x_prev| / h`). Clears the non-finite flag the probes may have set.
    fn probes_agree(&self, h: f64, x_prev: &[f64], x_new: &[f64]) -> bool {
        self.c.take_nonfinite();
        self.f_a
            .iter()
            .zip(&self.f_b)
            .zip(x_prev.iter().zip(x_new))
            .all(|((&fa, &fb), (&x0, &x1))| {
                let scale = fa.abs().max(fb.abs()).max((x1 - x0).abs() / h);
                fa.is_finite() && fb.is_finite() && (fb - fa).abs() <= 1e-6 * scale
            })
    }

    /// Whether the right-hand side is continuous in time at the time event `te` with the
    /// state `x` (the state there): evaluated at `te ∓ 1e-9 max(|te|, t_end - t0)`, the same
    /// test as [`Ctx::continuous_across`]. A time event whose switch is multiplied away (a
    /// schedule of a disabled open-loop command) needs no restart.
    fn continuous_in_time(&mut self, te: f64, x: &[f64], h: f64, x_prev: &[f64]) -> bool {
        let d = 1e-9 * te.abs().max(self.opts.t_end - self.opts.t0);
        self.c.rhs(te - d, x, &mut self.f_a);
        self.c.rhs(te + d, x, &mut self.f_b);
        self.probes_agree(h, x_prev, x)
    }

    /// Run one segment with a freshly started stepper (at `self.t`, `self.x`).
    pub fn drive(
        &mut self,
        st: &mut dyn Stepper,
        sol: &mut Solution,
    ) -> Result<SegEnd, SolveError> {
        let n = self.x.len();
        let nr = self.nr;
        let mut x_new = vec![0.0; n];
        let mut x_prev = self.x.clone();
        let (steps0, rej0, lu0) = (self.steps, self.rejected, self.lu);
        if nr > 0 {
            self.c.sys.roots(self.t, &self.x, &mut self.g_prev);
            for i in 0..nr {
                if self.g_prev[i] == 0.0 {
                    self.armed[i] = false;
                } else if !self.armed[i] && self.g_prev[i].abs() > self.band(i) {
                    self.armed[i] = true;
                }
            }
        }
        loop {
            let t_prev = st.t();
            let stop = self.next_stop();
            let step_result = st.step(stop);
            let (s, r, l) = st.work();
            self.steps = steps0 + s;
            self.rejected = rej0 + r;
            self.lu = lu0 + l;
            let reached = step_result?;
            let t_new = st.t();
            st.x(&mut x_new);
            if let Some(index) = x_new.iter().position(|v| !v.is_finite()) {
                return Err(SolveError::NonFinite { t: t_new, index });
            }
            self.c.take_nonfinite();
            if t_new <= t_prev {
                return Err(SolveError::StepSizeTooSmall {
                    t: t_new,
                    h: t_new - t_prev,
                });
            }
            // root events, in time order: a crossing with a continuous right-hand side is
            // recorded and stepped over; the first one with a jump restarts the integrator
            if nr > 0 {
                self.c.sys.roots(t_new, &x_new, &mut self.g_new);
                self.crossings.clear();
                for i in 0..nr {
                    let (gp, gn) = (self.g_prev[i], self.g_new[i]);
                    if !gn.is_finite() {
                        return Err(SolveError::NonFinite { t: t_new, index: i });
                    }
                    if self.armed[i] && gp != 0.0 && (gn == 0.0 || (gn > 0.0) != (gp > 0.0)) {
                        let (ta, te) = self.locate(st, i, t_prev, gp, t_new, gn)?;
                        self.crossings.push((te, ta, i));
                    }
                }
                self.crossings
                    .sort_by(|p, q| p.0.total_cmp(&q.0).then(p.2.cmp(&q.2)));
                let h = t_new - t_prev;
                let mut jump = None;
                for k in 0..self.crossings.len() {
                    let (te, ta, i) = self.crossings[k];
                    if self.continuous_across(st, ta, te, h, &x_prev, &x_new)? {
                        sol.events.push((te, i));
                    } else {
                        jump = Some((te, i));
                        break;
                    }
                }
                if let Some((te, i)) = jump {
                    let mut xe = vec![0.0; n];
                    if te == t_new {
                        xe.copy_from_slice(&x_new);
                    } else {
                        st.interpolate(te, &mut xe)?;
                    }
                    self.emit(st, sol, te, &xe)?;
                    sol.events.push((te, i));
                    let span = self.opts.t_end - self.opts.t0;
                    if te - self.last_event < 1e-6 * span {
                        self.burst += 1;
                    } else {
                        self.burst = 1;
                    }
                    self.last_event = te;
                    if self.burst > MAX_EVENT_BURST {
                        return Err(SolveError::Chattering {
                            t: te,
                            root: i,
                            count: self.burst,
                        });
                    }
                    self.armed[i] = false;
                    self.t = te;
                    self.x = xe;
                    if te >= self.opts.t_end {
                        return Ok(SegEnd::Done);
                    }
                    if te >= stop {
                        self.te_next += 1;
                    }
                    self.check_limits(te)?;
                    return Ok(SegEnd::Restart);
                }
                for i in 0..nr {
                    self.gmax[i] = self.gmax[i].max(self.g_new[i].abs());
                    if !self.armed[i] && self.g_new[i].abs() > self.band(i) {
                        self.armed[i] = true;
                    }
                }
                std::mem::swap(&mut self.g_prev, &mut self.g_new);
            }
            self.emit(st, sol, t_new, &x_new)?;
            if reached || t_new >= stop {
                self.t = stop;
                self.x.copy_from_slice(&x_new);
                if stop >= self.opts.t_end {
                    return Ok(SegEnd::Done);
                }
                self.te_next += 1;
                self.check_limits(stop)?;
                let h = t_new - t_prev;
                if st.resumes_after_stop() && self.continuous_in_time(stop, &x_new, h, &x_prev) {
                    x_prev.copy_from_slice(&x_new);
                    continue; // nothing jumps here: the same integrator goes on
                }
                return Ok(SegEnd::Restart);
            }
            x_prev.copy_from_slice(&x_new);
            self.check_limits(t_new)?;
        }
    }

    fn check_limits(&mut self, t: f64) -> Result<(), SolveError> {
        // A switching model whose steps stop advancing: the right-hand side switches at
        // every step (a relay that chatters, a sliding mode the ODE cannot follow) while
        // no event is located; say so rather than wait for the step budget.
        let span = self.opts.t_end - self.opts.t0;
        if self.steps >= self.stall.1 + STALL_STEPS {
            if self.nr > 0 && t - self.stall.0 < STALL_FRACTION * span {
                return Err(self.stalled(t, self.stall));
            }
            self.stall_prev = self.stall;
            self.stall = (t, self.steps);
        }
        if self.steps >= self.opts.max_steps {
            // The budget spent creeping along a switch (the last window covered under 1 %
            // of the span, a switching function at zero): that is the cause to report.
            let window = if self.steps > self.stall.1 + STALL_STEPS / 2 {
                self.stall
            } else {
                self.stall_prev
            };
            if self.nr > 0
                && self.steps > window.1
                && t - window.0 < 0.01 * span
                && self.nearest_root().1 < 1e-3
            {
                return Err(self.stalled(t, window));
            }
            return Err(SolveError::MaxSteps {
                t,
                steps: self.steps,
            });
        }
        if let Some(c) = &self.opts.cancel {
            if c.load(std::sync::atomic::Ordering::Relaxed) {
                return Err(SolveError::Interrupted { t });
            }
        }
        if let Some(limit) = self.opts.wall_clock_limit {
            if self.started.elapsed() > limit {
                return Err(SolveError::WallClockLimit { t, limit });
            }
        }
        Ok(())
    }

    /// The switching function nearest to zero after the last accepted step (relative to
    /// its largest magnitude so far): (index, ratio).
    fn nearest_root(&self) -> (usize, f64) {
        let r = |i: usize| self.g_prev[i].abs() / self.gmax[i].max(f64::MIN_POSITIVE);
        (0..self.nr)
            .map(|i| (i, r(i)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, f64::INFINITY))
    }

    /// The run is stuck at a switch (see [`SolveError::Stalled`]).
    fn stalled(&self, t: f64, window: (f64, usize)) -> SolveError {
        SolveError::Stalled {
            t,
            root: self.nearest_root().0,
            steps: self.steps - window.1,
            from: window.0,
        }
    }

    /// Map a failure of the integrator library, preferring a non-finite rhs as the cause.
    pub fn nonfinite_cause(&self) -> Option<SolveError> {
        self.c
            .take_nonfinite()
            .map(|(t, index)| SolveError::NonFinite { t, index })
    }
}
