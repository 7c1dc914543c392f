//! The model's equations as `diffsol` operators, with the Jacobian's structural pattern
//! taken from the compiled model instead of found by probing.
//!
//! `diffsol`'s closure builder finds the pattern of a sparse Jacobian by multiplying it with
//! one NaN probe vector per column: n Jacobian-vector products on n probe vectors of length
//! n, O(n^2) time and memory (for the 2,009 states of the hose line in 1,000 segments,
//! 4 million probe entries and 13 % of the solve). The compiled model knows the exact
//! pattern already ([`crate::solve::OdeSystem::jacobian_pattern`], the one [`Counted::jvp`]
//! multiplies with), so the equations here hand it over; the matrix is still assembled by
//! `diffsol`'s column colouring, one Jacobian-vector product per colour.

use diffsol::matrix::sparsity::MatrixSparsity;
use diffsol::{
    ConstantOp, JacobianColoring, Matrix, NonLinearOp, NonLinearOpJacobian, OdeEquations,
    OdeEquationsRef, Op, ParameterisedOp, UnitCallable, Vector,
};

use super::counted::Counted;

/// The right-hand side, its Jacobian and the initial state of one integration segment.
pub(crate) struct Equations<'c, 'a, M: Matrix<T = f64>> {
    c: &'c Counted<'a>,
    n: usize,
    x0: Vec<f64>,
    ctx: M::C,
    sparsity: Option<M::Sparsity>,
    coloring: Option<JacobianColoring<M>>,
}

impl<'c, 'a, M: Matrix<T = f64>> Equations<'c, 'a, M> {
    /// Equations of `c` starting from `x0`. For a sparse matrix type the Jacobian's
    /// pattern is `c.pattern` (sorted by column, then row); a dense matrix is assembled
    /// column by column (n products), as `diffsol` does for dense closures.
    pub(crate) fn new(c: &'c Counted<'a>, x0: Vec<f64>) -> Result<Self, String> {
        let n = c.n;
        let ctx = M::C::default();
        let (sparsity, coloring) = if M::is_sparse() {
            let mut nz = c.pattern.clone();
            nz.sort_unstable_by_key(|&(r, col)| (col, r));
            nz.dedup();
            let s = M::Sparsity::try_from_indices(n, n, nz.clone())
                .map_err(|e| format!("the Jacobian pattern is not a valid sparsity: {e}"))?;
            let coloring = JacobianColoring::new(&s, &nz, ctx.clone());
            (Some(s), Some(coloring))
        } else {
            (None, None)
        };
        Ok(Equations {
            c,
            n,
            x0,
            ctx,
            sparsity,
            coloring,
        })
    }
}

/// The right-hand side operator.
pub(crate) struct Rhs<'e, 'c, 'a, M: Matrix<T = f64>> {
    eq: &'e Equations<'c, 'a, M>,
}

/// The initial-state operator.
pub(crate) struct Init<'e, 'c, 'a, M: Matrix<T = f64>> {
    eq: &'e Equations<'c, 'a, M>,
}

macro_rules! impl_op {
    ($t:ident) => {
        impl<M: Matrix<T = f64>> Op for $t<'_, '_, '_, M> {
            type M = M;
            type V = M::V;
            type T = f64;
            type C = M::C;
            fn context(&self) -> &M::C {
                &self.eq.ctx
            }
            fn nstates(&self) -> usize {
                self.eq.n
            }
            fn nout(&self) -> usize {
                self.eq.n
            }
            fn nparams(&self) -> usize {
                0
            }
        }
    };
}
impl_op!(Rhs);
impl_op!(Init);

impl<M: Matrix<T = f64>> Op for Equations<'_, '_, M> {
    type M = M;
    type V = M::V;
    type T = f64;
    type C = M::C;
    fn context(&self) -> &M::C {
        &self.ctx
    }
    fn nstates(&self) -> usize {
        self.n
    }
    fn nout(&self) -> usize {
        self.n
    }
    fn nparams(&self) -> usize {
        0
    }
}

impl<M: Matrix<T = f64>> NonLinearOp for Rhs<'_, '_, '_, M> {
    fn call_inplace(&self, x: &M::V, t: f64, y: &mut M::V) {
        let c = self.eq.c;
        y.for_each_batch_host([x], |y, [x], _| c.rhs(t, x, y));
    }
}

impl<M: Matrix<T = f64>> NonLinearOpJacobian for Rhs<'_, '_, '_, M> {
    fn jac_mul_inplace(&self, x: &M::V, t: f64, v: &M::V, y: &mut M::V) {
        let c = self.eq.c;
        y.for_each_batch_host([x, v], |y, [x, v], _| c.jvp(t, x, v, y));
    }
    fn jacobian_inplace(&self, x: &M::V, t: f64, y: &mut M) {
        match self.eq.coloring.as_ref() {
            Some(coloring) => coloring.jacobian_inplace(self, x, t, y),
            None => self._default_jacobian_inplace(x, t, y),
        }
    }
    fn jacobian_sparsity(&self) -> Option<M::Sparsity> {
        self.eq.sparsity.clone()
    }
}

impl<M: Matrix<T = f64>> ConstantOp for Init<'_, '_, '_, M> {
    fn call_inplace(&self, _t: f64, y: &mut M::V) {
        let x0 = &self.eq.x0;
        y.for_each_batch_host([], |y, [], _| y.copy_from_slice(x0));
    }
}

impl<'e, 'c, 'a, M: Matrix<T = f64>> OdeEquationsRef<'e> for Equations<'c, 'a, M> {
    type Rhs = Rhs<'e, 'c, 'a, M>;
    type Mass = ParameterisedOp<'e, UnitCallable<M>>;
    type Init = Init<'e, 'c, 'a, M>;
    type Out = ParameterisedOp<'e, UnitCallable<M>>;
    type Root = ParameterisedOp<'e, UnitCallable<M>>;
    type Reset = ParameterisedOp<'e, UnitCallable<M>>;
}

impl<'c, 'a, M: Matrix<T = f64>> OdeEquations for Equations<'c, 'a, M> {
    fn rhs(&self) -> Rhs<'_, 'c, 'a, M> {
        Rhs { eq: self }
    }
    fn mass(&self) -> Option<ParameterisedOp<'_, UnitCallable<M>>> {
        None
    }
    fn init(&self) -> Init<'_, 'c, 'a, M> {
        Init { eq: self }
    }
    fn set_params(&mut self, _p: &M::V) {}
    fn get_params(&self, _p: &mut M::V) {}
}
