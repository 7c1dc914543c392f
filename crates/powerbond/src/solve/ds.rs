//! Adapter to the `diffsol` integrators (BDF, ESDIRK34, TR-BDF2, Tsit45).
//!
//! Each segment builds a fresh `diffsol` problem at the restart point from
//! [`Equations`]: the model's right-hand side, its Jacobian-vector product and the exact
//! structural pattern of its Jacobian (from the compiled model, not probed). `diffsol`
//! assembles its matrix column-colour by column-colour; [`Counted`] caches the model's
//! Jacobian values per `(t, x)`, so each assembly costs exactly one model Jacobian. Below
//! [`super::SPARSE_THRESHOLD`] states the matrix is dense (nalgebra, dense LU), from it on
//! sparse (faer CSC, [`PlainSparseLu`]). `diffsol`'s own root finder is not used: the
//! driver locates roots on `diffsol`'s interpolant.

use std::cell::RefCell;
use std::marker::PhantomData;
use std::panic::{catch_unwind, AssertUnwindSafe};

use diffsol::error::OdeSolverError;
use diffsol::{
    DiffsolError, FaerSparseMat, NalgebraLU, NalgebraMat, OdeBuilder, OdeEquations,
    OdeSolverMethod, OdeSolverStopReason, Vector,
};

use super::counted::Counted;
use super::driver::{Ctx, SegEnd, Stepper};
use super::ds_eqn::Equations;
use super::sparse_lu::PlainSparseLu;
use super::{Method, Solution, SolveError};

pub(crate) fn segment(
    ctx: &mut Ctx<'_, '_, '_>,
    sol: &mut Solution,
    method: Method,
) -> Result<SegEnd, SolveError> {
    let t = ctx.t;
    let sparse = ctx.opts.linear_solver.use_sparse(ctx.x.len());
    let res = catch_unwind(AssertUnwindSafe(|| {
        if sparse {
            segment_sparse(ctx, sol, method)
        } else {
            segment_dense(ctx, sol, method)
        }
    }));
    match res {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "panic inside diffsol".to_string());
            Err(SolveError::Integrator {
                t,
                msg: format!("diffsol panicked: {msg}"),
            })
        }
    }
}

macro_rules! typed_segment {
    ($name:ident, $m:ty, $ls:ty) => {
        fn $name(
            ctx: &mut Ctx<'_, '_, '_>,
            sol: &mut Solution,
            method: Method,
        ) -> Result<SegEnd, SolveError> {
            let c: &Counted<'_> = ctx.c;
            let n = c.n;
            let t0 = ctx.t;
            let x_start = ctx.x.clone();
            let opts = ctx.opts;
            let atol: Vec<f64> = if opts.atol.len() == 1 {
                vec![opts.atol[0]; n]
            } else {
                opts.atol.clone()
            };
            let remaining = opts.t_end - t0;
            let h0 = opts
                .h0
                .unwrap_or(remaining)
                .min(opts.h_max.unwrap_or(f64::INFINITY));
            let eqn = Equations::<$m>::new(c, x_start)
                .map_err(|msg| SolveError::Integrator { t: t0, msg })?;
            let mut problem = OdeBuilder::<$m>::new()
                .t0(t0)
                .rtol(opts.rtol)
                .atol(atol)
                .h0(h0)
                .build_from_eqn(eqn)
                .map_err(|e| map_err(ctx, e, t0, 0.0))?;
            // the driver counts steps over all segments itself
            problem.ode_options.max_number_timesteps = usize::MAX;
            let h_max = opts.h_max;
            match method {
                Method::Bdf => {
                    let s = problem.bdf::<$ls>().map_err(|e| map_err(ctx, e, t0, 0.0))?;
                    ctx.drive(&mut DsStepper::new(s, n, h_max), sol)
                }
                Method::Esdirk => {
                    let s = problem
                        .esdirk34::<$ls>()
                        .map_err(|e| map_err(ctx, e, t0, 0.0))?;
                    ctx.drive(&mut DsStepper::new(s, n, h_max), sol)
                }
                Method::TrBdf2 => {
                    let s = problem
                        .tr_bdf2::<$ls>()
                        .map_err(|e| map_err(ctx, e, t0, 0.0))?;
                    ctx.drive(&mut DsStepper::new(s, n, h_max), sol)
                }
                Method::Explicit => {
                    let s = problem.tsit45().map_err(|e| map_err(ctx, e, t0, 0.0))?;
                    ctx.drive(&mut DsStepper::new(s, n, h_max), sol)
                }
                Method::Auto | Method::FixedStep { .. } => Err(SolveError::Integrator {
                    t: t0,
                    msg: format!("method {method} is not a diffsol method"),
                }),
            }
            .map_err(|e| match e {
                SolveError::Integrator { .. }
                | SolveError::ConvergenceFailure { .. }
                | SolveError::StepSizeTooSmall { .. } => ctx.nonfinite_cause().unwrap_or(e),
                e => e,
            })
        }
    };
}

typed_segment!(segment_dense, NalgebraMat<f64>, NalgebraLU<f64>);
typed_segment!(segment_sparse, FaerSparseMat<f64>, PlainSparseLu);

fn map_err(ctx: &Ctx<'_, '_, '_>, e: DiffsolError, t: f64, h: f64) -> SolveError {
    if let Some(nf) = ctx.nonfinite_cause() {
        return nf;
    }
    from_diffsol(e, t, h)
}

fn from_diffsol(e: DiffsolError, t: f64, h: f64) -> SolveError {
    match e {
        DiffsolError::OdeSolverError(OdeSolverError::StepSizeTooSmall { time }) => {
            SolveError::StepSizeTooSmall { t: time, h }
        }
        DiffsolError::OdeSolverError(
            OdeSolverError::TooManyNonlinearSolverFailures { time, .. }
            | OdeSolverError::TooManyErrorTestFailures { time, .. },
        ) => SolveError::ConvergenceFailure { t: time },
        DiffsolError::OdeSolverError(OdeSolverError::TooManyTimesteps { time, num_steps }) => {
            SolveError::MaxSteps {
                t: time,
                steps: num_steps,
            }
        }
        other => SolveError::Integrator {
            t,
            msg: other.to_string(),
        },
    }
}

struct DsStepper<'a, Eqn: OdeEquations, S> {
    solver: S,
    n: usize,
    h_max: Option<f64>,
    stop_set: f64,
    /// Reused interpolation result (no allocation per output instant).
    scratch: RefCell<Option<Eqn::V>>,
    _eqn: PhantomData<&'a Eqn>,
}

impl<'a, Eqn, S> DsStepper<'a, Eqn, S>
where
    Eqn: OdeEquations<T = f64> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    fn new(solver: S, n: usize, h_max: Option<f64>) -> Self {
        DsStepper {
            solver,
            n,
            h_max,
            stop_set: f64::NAN,
            scratch: RefCell::new(None),
            _eqn: PhantomData,
        }
    }
}

impl<'a, Eqn, S> Stepper for DsStepper<'a, Eqn, S>
where
    Eqn: OdeEquations<T = f64> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    fn t(&self) -> f64 {
        self.solver.state().t
    }

    fn x(&self, out: &mut [f64]) {
        let y = self.solver.state().y;
        for (i, o) in out.iter_mut().enumerate().take(self.n) {
            *o = y.get_index(i);
        }
    }

    fn step(&mut self, stop: f64) -> Result<bool, SolveError> {
        let t = self.t();
        let target = match self.h_max {
            Some(hm) if t + hm < stop => t + hm,
            _ => stop,
        };
        if target != self.stop_set {
            self.solver
                .set_stop_time(target)
                .map_err(|e| from_diffsol(e, t, 0.0))?;
            self.stop_set = target;
        }
        match self.solver.step() {
            Ok(OdeSolverStopReason::TstopReached) => {
                self.stop_set = f64::NAN;
                Ok(target == stop)
            }
            Ok(_) => Ok(false),
            Err(e) => {
                let h = self.solver.state().h;
                Err(from_diffsol(e, self.t(), h))
            }
        }
    }

    fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<(), SolveError> {
        let mut scratch = self.scratch.borrow_mut();
        match scratch.as_mut() {
            Some(v) => self
                .solver
                .interpolate_inplace(t, v)
                .map_err(|e| from_diffsol(e, t, 0.0))?,
            None => {
                let v = self
                    .solver
                    .interpolate(t)
                    .map_err(|e| from_diffsol(e, t, 0.0))?;
                *scratch = Some(v);
            }
        }
        if let Some(v) = scratch.as_ref() {
            for (i, o) in out.iter_mut().enumerate().take(self.n) {
                *o = v.get_index(i);
            }
        }
        Ok(())
    }

    fn resumes_after_stop(&self) -> bool {
        true
    }

    fn work(&self) -> (usize, usize, usize) {
        let s = self.solver.get_statistics();
        (
            s.number_of_steps,
            s.number_of_error_test_failures + s.number_of_nonlinear_solver_fails,
            s.number_of_linear_solver_setups,
        )
    }
}
