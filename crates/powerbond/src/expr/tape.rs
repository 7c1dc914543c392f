//! A flat, allocation-free evaluator for a set of expressions.
//!
//! The tape is compiled once per model: every reachable node becomes one instruction
//! writing its own slot (single assignment). Instructions that depend only on
//! parameters and constants form a prologue that runs once per parameter set
//! ([`Tape::set_params`]); [`Tape::eval`] runs the rest.

use super::{
    clamp, eval_f1, eval_f2, fx_map, Func1, Func2, FxHashMap, LookupTable, Node, Pool, Var, E,
};

/// One instruction; operands are slot indices.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Op {
    Const(f64),
    Time,
    State(u32),
    Param(u32),
    Input(u32),
    Loop(u32),
    Add(u32, u32),
    Sub(u32, u32),
    Neg(u32),
    Mul(u32, u32),
    Div(u32, u32),
    Pow(u32, u32),
    Powi(u32, i32),
    F1(Func1, u32),
    F2(Func2, u32, u32),
    Clamp(u32, u32, u32),
    IfPos(u32, u32, u32),
    Table(u32, u32),
}

/// Error building a tape.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TapeError {
    /// An algebraic-loop unknown survived compilation (an internal error).
    #[error("internal error: unknown {0} left in an expression to evaluate")]
    UnresolvedUnknown(u32),
}

/// Compiled evaluator of `outputs` as functions of time, states, parameters and inputs.
#[derive(Clone, Debug)]
pub struct Tape {
    ops: Vec<Op>,
    /// Number of prologue (parameter-only) instructions at the start of `ops`.
    n_pre: usize,
    outputs: Vec<u32>,
    tables: Vec<LookupTable>,
    slots: Vec<f64>,
    n_inputs: usize,
    /// Largest state index read + 1.
    #[cfg_attr(not(feature = "jit"), allow(dead_code))]
    need_x: usize,
    /// Largest loop-unknown index read + 1.
    #[cfg_attr(not(feature = "jit"), allow(dead_code))]
    need_z: usize,
    /// Native code of the dynamic part, when compiled ([`Tape::compile_native`]).
    #[cfg(feature = "jit")]
    native: Option<std::sync::Arc<super::jit::JitCode>>,
    /// Evaluations so far, and after how many the tape compiles itself to native code
    /// ([`Tape::compile_native_after`]).
    #[cfg_attr(not(feature = "jit"), allow(dead_code))]
    evals: usize,
    #[cfg_attr(not(feature = "jit"), allow(dead_code))]
    native_after: Option<usize>,
}

impl Tape {
    /// Compile the expressions `outputs` of `pool`.
    pub fn new(pool: &Pool, outputs: &[E]) -> Result<Tape, TapeError> {
        let order = pool.reachable(outputs);
        // Which nodes depend on anything but parameters and constants?
        let mut dynamic: FxHashMap<E, bool> = fx_map(order.len());
        for &e in &order {
            let dynm = match pool.node(e) {
                Node::Const(_) => false,
                Node::Var(Var::Param(_)) => false,
                Node::Var(Var::Unknown(i)) => return Err(TapeError::UnresolvedUnknown(i)),
                Node::Var(_) => true,
                _ => pool.children(e).as_slice().iter().any(|c| dynamic[c]),
            };
            dynamic.insert(e, dynm);
        }
        // Peephole: `a + (-b)` (how the pool writes a - b) becomes one `Sub(a, b)`; a
        // negation that is only used by such sums gets no instruction of its own.
        let neg_of = |e: E| match pool.node(e) {
            Node::F1(Func1::Neg, inner) => Some(inner),
            _ => None,
        };
        let fused_sub = |e: E| -> Option<(E, E, E)> {
            match pool.node(e) {
                Node::Add(a, b) => match (neg_of(b), neg_of(a)) {
                    (Some(ib), _) => Some((a, ib, b)),
                    (None, Some(ia)) => Some((b, ia, a)),
                    _ => None,
                },
                _ => None,
            }
        };
        let mut uses: FxHashMap<E, u32> = fx_map(order.len());
        let mut absorbed: FxHashMap<E, u32> = fx_map(16);
        for &e in &order {
            for &c in pool.children(e).as_slice() {
                *uses.entry(c).or_insert(0) += 1;
            }
            if let Some((_, _, neg)) = fused_sub(e) {
                *absorbed.entry(neg).or_insert(0) += 1;
            }
        }
        for o in outputs {
            *uses.entry(*o).or_insert(0) += 1;
        }
        let skipped = |e: E| -> bool {
            neg_of(e).is_some()
                && absorbed
                    .get(&e)
                    .is_some_and(|&k| uses.get(&e).copied().unwrap_or(0) == k)
        };
        // Prologue first (it only depends on itself), then the dynamic part, each in
        // topological order.
        let mut slot_of: FxHashMap<E, u32> = fx_map(order.len());
        let mut ops = Vec::with_capacity(order.len());
        let mut tables: Vec<LookupTable> = Vec::new();
        let mut table_map: FxHashMap<u32, u32> = fx_map(4);
        let mut n_inputs = 0usize;
        let mut n_pre = 0;
        for phase in [false, true] {
            for &e in &order {
                if dynamic[&e] != phase || skipped(e) {
                    continue;
                }
                let s = |x: E| slot_of[&x];
                let op = match pool.node(e) {
                    Node::Const(b) => Op::Const(f64::from_bits(b)),
                    Node::Var(v) => match v {
                        Var::Time => Op::Time,
                        Var::State(i) => Op::State(i),
                        Var::Param(i) => Op::Param(i),
                        Var::Input(i) => {
                            n_inputs = n_inputs.max(i as usize + 1);
                            Op::Input(i)
                        }
                        Var::Unknown(i) => return Err(TapeError::UnresolvedUnknown(i)),
                        Var::Loop(i) => Op::Loop(i),
                    },
                    Node::Add(a, b) => match fused_sub(e) {
                        Some((x, y, _)) => Op::Sub(s(x), s(y)),
                        None => Op::Add(s(a), s(b)),
                    },
                    Node::F1(Func1::Neg, a) => Op::Neg(s(a)),
                    Node::Mul(a, b) => Op::Mul(s(a), s(b)),
                    Node::Div(a, b) => Op::Div(s(a), s(b)),
                    Node::Pow(a, b) => match pool.as_const(b) {
                        Some(n) if n.fract() == 0.0 && n.abs() <= 16.0 => Op::Powi(s(a), n as i32),
                        _ => Op::Pow(s(a), s(b)),
                    },
                    Node::F1(f, a) => Op::F1(f, s(a)),
                    Node::F2(f, a, b) => Op::F2(f, s(a), s(b)),
                    Node::Clamp(a, b, c) => Op::Clamp(s(a), s(b), s(c)),
                    Node::IfPos(a, b, c) => Op::IfPos(s(a), s(b), s(c)),
                    Node::Table(t, a) => {
                        let local = *table_map.entry(t).or_insert_with(|| {
                            tables.push(pool.table(t).clone());
                            (tables.len() - 1) as u32
                        });
                        Op::Table(local, s(a))
                    }
                };
                slot_of.insert(e, ops.len() as u32);
                ops.push(op);
            }
            if !phase {
                n_pre = ops.len();
            }
        }
        let outputs = outputs.iter().map(|e| slot_of[e]).collect();
        let slots = vec![f64::NAN; ops.len()];
        let (mut need_x, mut need_z) = (0usize, 0usize);
        for op in &ops {
            match *op {
                Op::State(i) => need_x = need_x.max(i as usize + 1),
                Op::Loop(i) => need_z = need_z.max(i as usize + 1),
                _ => {}
            }
        }
        Ok(Tape {
            ops,
            n_pre,
            outputs,
            tables,
            slots,
            n_inputs,
            need_x,
            need_z,
            #[cfg(feature = "jit")]
            native: None,
            evals: 0,
            native_after: None,
        })
    }

    /// Compile the dynamic part into native code (Cranelift), which [`Tape::eval`] then
    /// runs instead of the interpreter, with the same results. Returns whether native
    /// code is in use: false without the `jit` feature, on a platform Cranelift does not
    /// support, or if code generation failed (the tape stays interpreted).
    pub fn compile_native(&mut self) -> bool {
        #[cfg(feature = "jit")]
        {
            if self.native.is_none() {
                self.native =
                    super::jit::compile(&self.ops, self.n_pre, &self.outputs, self.tables.len())
                        .map(std::sync::Arc::new);
            }
            self.native.is_some()
        }
        #[cfg(not(feature = "jit"))]
        {
            false
        }
    }

    /// Compile to native code once the tape has been evaluated `evals` times, `0`: now
    /// (tiered: a tape evaluated only at the output instants or for a few Jacobians is
    /// cheaper to interpret than to compile, one that runs in every step is not). The
    /// results are the same before and after.
    pub fn compile_native_after(&mut self, evals: usize) {
        if evals == 0 {
            self.native_after = None;
            self.compile_native();
        } else {
            self.native_after = Some(evals);
        }
    }

    /// The caller is about to evaluate the tape `evals` more times (the output tape
    /// before the rows of a finished run): compile now when that reaches the tiered
    /// threshold set by [`Tape::compile_native_after`], rather than interpreting up to
    /// the threshold first. Nothing when no threshold is pending.
    pub fn expect_evals(&mut self, evals: usize) {
        #[cfg(feature = "jit")]
        if let Some(after) = self.native_after {
            if self.evals.saturating_add(evals) >= after {
                self.native_after = None;
                self.compile_native();
            }
        }
        #[cfg(not(feature = "jit"))]
        let _ = evals;
    }

    /// Whether [`Tape::eval`] runs native code.
    pub fn is_native(&self) -> bool {
        #[cfg(feature = "jit")]
        {
            self.native.is_some()
        }
        #[cfg(not(feature = "jit"))]
        {
            false
        }
    }

    /// Evaluate with the interpreter even when native code exists (for checks).
    pub fn eval_interpreted(
        &mut self,
        t: f64,
        x: &[f64],
        inputs: &[f64],
        loops: &[f64],
        out: &mut [f64],
    ) {
        let slots = &mut self.slots[..self.ops.len()];
        for (k, op) in self.ops.iter().enumerate().skip(self.n_pre) {
            let v = exec(op, slots, &self.tables, t, x, &[], inputs, loops);
            slots[k] = v;
        }
        for (o, &s) in out.iter_mut().zip(&self.outputs) {
            *o = self.slots[s as usize];
        }
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Number of instructions (a measure of the evaluation cost).
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    /// Number of instructions run per evaluation (without the parameter-only prologue).
    pub fn dynamic_len(&self) -> usize {
        self.ops.len() - self.n_pre
    }

    /// True when the tape has no instruction.
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// Number of external inputs the tape reads.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Run the parameter-only prologue. Must be called before [`Tape::eval`] and again
    /// whenever the parameters change.
    pub fn set_params(&mut self, params: &[f64]) {
        for k in 0..self.n_pre {
            let v = exec(
                &self.ops[k],
                &self.slots,
                &self.tables,
                0.0,
                &[],
                params,
                &[],
                &[],
            );
            self.slots[k] = v;
        }
    }

    /// Evaluate all outputs at time `t` (s) and state `x` into `out`; `inputs` holds the
    /// external inputs (may be empty when the tape reads none). Does not allocate.
    pub fn eval(&mut self, t: f64, x: &[f64], inputs: &[f64], out: &mut [f64]) {
        self.eval_with_loops(t, x, inputs, &[], out)
    }

    /// [`Tape::eval`] with the values of nonlinear-loop unknowns (`Var::Loop`).
    pub fn eval_with_loops(
        &mut self,
        t: f64,
        x: &[f64],
        inputs: &[f64],
        loops: &[f64],
        out: &mut [f64],
    ) {
        #[cfg(feature = "jit")]
        if let Some(after) = self.native_after {
            self.evals += 1;
            if self.evals >= after {
                self.native_after = None;
                self.compile_native();
            }
        }
        #[cfg(feature = "jit")]
        if let Some(code) = &self.native {
            if x.len() >= self.need_x
                && inputs.len() >= self.n_inputs
                && loops.len() >= self.need_z
                && out.len() >= self.outputs.len()
            {
                // SAFETY: the slots hold the prologue (`slots.len() == ops.len()`), the
                // lengths of x, inputs, loops and out were checked against what the code
                // reads and writes just above, and the tables are this tape's.
                #[allow(unsafe_code)]
                unsafe {
                    code.call(
                        self.slots.as_ptr(),
                        t,
                        x.as_ptr(),
                        inputs.as_ptr(),
                        loops.as_ptr(),
                        self.tables.as_ptr(),
                        out.as_mut_ptr(),
                    );
                }
                return;
            }
        }
        self.eval_interpreted(t, x, inputs, loops, out);
    }
}

/// One instruction: its value from the slots written before it.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn exec(
    op: &Op,
    s: &[f64],
    tables: &[LookupTable],
    t: f64,
    x: &[f64],
    p: &[f64],
    u: &[f64],
    z: &[f64],
) -> f64 {
    let g = |i: u32| s[i as usize];
    match *op {
        Op::Const(c) => c,
        Op::Time => t,
        Op::State(i) => x.get(i as usize).copied().unwrap_or(f64::NAN),
        Op::Param(i) => p.get(i as usize).copied().unwrap_or(f64::NAN),
        Op::Input(i) => u.get(i as usize).copied().unwrap_or(0.0),
        Op::Loop(i) => z.get(i as usize).copied().unwrap_or(f64::NAN),
        Op::Add(a, b) => g(a) + g(b),
        Op::Sub(a, b) => g(a) - g(b),
        Op::Neg(a) => -g(a),
        Op::Mul(a, b) => g(a) * g(b),
        Op::Div(a, b) => g(a) / g(b),
        Op::Pow(a, b) => g(a).powf(g(b)),
        Op::Powi(a, n) => g(a).powi(n),
        Op::F1(f, a) => eval_f1(f, g(a)),
        Op::F2(f, a, b) => eval_f2(f, g(a), g(b)),
        Op::Clamp(a, lo, hi) => clamp(g(a), g(lo), g(hi)),
        Op::IfPos(c, a, b) => {
            if g(c) > 0.0 {
                g(a)
            } else {
                g(b)
            }
        }
        Op::Table(t, a) => tables[t as usize].eval(g(a)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tape_matches_direct_evaluation_and_hoists_parameters() {
        let mut p = Pool::new();
        let x = p.var(Var::State(0));
        let k = p.var(Var::Param(0));
        let m = p.var(Var::Param(1));
        let km = p.div(k, m);
        let sq = p.f1(Func1::Sqrt, km);
        let e = p.mul(sq, x);
        let e2 = p.powf(x, 3.0);
        let mut tape = Tape::new(&p, &[e, e2]).unwrap();
        assert_eq!(tape.n_pre, 5); // k, m, k/m, sqrt, and nothing else depends only on params
        tape.set_params(&[4.0, 1.0]);
        let mut out = [0.0; 2];
        tape.eval(0.0, &[3.0], &[], &mut out);
        assert_eq!(out, [6.0, 27.0]);
        tape.set_params(&[9.0, 1.0]);
        tape.eval(0.0, &[3.0], &[], &mut out);
        assert_eq!(out[0], 9.0);
        let direct = p.eval(e, &|v| match v {
            Var::State(0) => 3.0,
            Var::Param(0) => 9.0,
            Var::Param(1) => 1.0,
            _ => 0.0,
        });
        assert_eq!(direct, out[0]);
    }

    #[test]
    fn differences_fuse_into_one_instruction_and_shared_negations_stay() {
        let mut p = Pool::new();
        let x = p.var(Var::State(0));
        let y = p.var(Var::State(1));
        let d = p.sub(x, y); // x + (-y): one Sub, no Neg
        let mut tape = Tape::new(&p, &[d]).unwrap();
        assert_eq!(tape.len(), 3); // x, y, x - y
        tape.set_params(&[]);
        let mut out = [0.0];
        tape.eval(0.0, &[5.0, 3.0], &[], &mut out);
        assert_eq!(out, [2.0]);
        // -y also used on its own (and as an output): kept
        let ny = p.neg(y);
        let z = p.var(Var::State(2));
        let m = p.mul(ny, z);
        let mut tape = Tape::new(&p, &[d, m, ny]).unwrap();
        tape.set_params(&[]);
        let mut out = [0.0; 3];
        tape.eval(0.0, &[5.0, 3.0, 2.0], &[], &mut out);
        assert_eq!(out, [2.0, -6.0, -3.0]);
    }

    #[test]
    fn unknowns_are_rejected() {
        let mut p = Pool::new();
        let z = p.var(Var::Unknown(3));
        assert_eq!(
            Tape::new(&p, &[z]).unwrap_err(),
            TapeError::UnresolvedUnknown(3)
        );
    }

    /// Deterministic xorshift generator (no seed files, no extra dependency).
    #[cfg(feature = "jit")]
    struct Rng(u64);

    #[cfg(feature = "jit")]
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn below(&mut self, n: usize) -> usize {
            (self.next() % n as u64) as usize
        }
        fn value(&mut self) -> f64 {
            const SPECIAL: [f64; 9] = [0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, 1e300, 2.0, -3.0];
            match self.below(8) {
                0 => SPECIAL[self.below(SPECIAL.len())],
                1 => f64::NAN,
                2 => f64::INFINITY * if self.below(2) == 0 { 1.0 } else { -1.0 },
                _ => ((self.next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 20.0,
            }
        }
    }

    /// Same value, or both NaN; the sign of a zero (and so of an infinity divided by
    /// it) may differ where IEEE leaves it open (`max(-0, +0)`).
    #[cfg(feature = "jit")]
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits()
            || (a.is_nan() && b.is_nan())
            || a == b
            || (a.abs() == b.abs() && (a == 0.0 || a.is_infinite()))
    }

    /// Native code computes what the interpreter computes, on random expression DAGs
    /// over every instruction kind, at random points including zeros, infinities and NaN.
    #[cfg(feature = "jit")]
    #[test]
    fn jit_matches_interpreter() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let f1s = [
            Func1::Neg,
            Func1::Sin,
            Func1::Cos,
            Func1::Tan,
            Func1::Exp,
            Func1::Ln,
            Func1::Sqrt,
            Func1::Abs,
            Func1::Sign,
            Func1::Tanh,
            Func1::Atan,
            Func1::Asin,
            Func1::Acos,
            Func1::Sinh,
            Func1::Cosh,
            Func1::Step,
        ];
        let f2s = [Func2::Max, Func2::Min, Func2::Atan2, Func2::Sroot];
        let mut checked = 0usize;
        for _graph in 0..300 {
            let mut p = Pool::new();
            let table = p.add_table(LookupTable {
                x: vec![-1.0, 0.0, 2.0, 5.0],
                y: vec![3.0, -1.0, 0.5, 4.0],
            });
            let mut nodes: Vec<E> = Vec::new();
            for i in 0..4 {
                nodes.push(p.var(Var::State(i)));
            }
            for i in 0..3 {
                nodes.push(p.var(Var::Param(i)));
            }
            nodes.push(p.time());
            nodes.push(p.var(Var::Input(0)));
            nodes.push(p.var(Var::Loop(0)));
            for _ in 0..3 {
                let v = rng.value();
                nodes.push(p.c(v));
            }
            for _ in 0..40 {
                let a = nodes[rng.below(nodes.len())];
                let b = nodes[rng.below(nodes.len())];
                let c = nodes[rng.below(nodes.len())];
                let e = match rng.below(12) {
                    0 => p.add(a, b),
                    1 => p.sub(a, b),
                    2 => p.mul(a, b),
                    3 => p.div(a, b),
                    4 => p.pow(a, b),
                    5 => p.powf(a, rng.below(13) as f64 - 6.0),
                    6 => p.f1(f1s[rng.below(f1s.len())], a),
                    7 => p.f2(f2s[rng.below(f2s.len())], a, b),
                    8 => p.clamp(a, b, c),
                    9 => p.if_pos(a, b, c),
                    10 => p.table_lookup(table, a),
                    _ => p.powf(a, 0.5 * rng.below(7) as f64),
                };
                nodes.push(e);
            }
            let outs: Vec<E> = (0..8).map(|_| nodes[rng.below(nodes.len())]).collect();
            let mut tape = Tape::new(&p, &outs).unwrap();
            let params: Vec<f64> = (0..3).map(|_| rng.value()).collect();
            tape.set_params(&params);
            assert!(tape.compile_native(), "no native code on this platform");
            for _point in 0..20 {
                let x: Vec<f64> = (0..4).map(|_| rng.value()).collect();
                let (t, u, z) = (rng.value(), [rng.value()], [rng.value()]);
                let mut native = vec![0.0; outs.len()];
                let mut interp = vec![0.0; outs.len()];
                tape.eval_with_loops(t, &x, &u, &z, &mut native);
                tape.eval_interpreted(t, &x, &u, &z, &mut interp);
                for k in 0..outs.len() {
                    assert!(
                        same(native[k], interp[k]),
                        "output {k}: native {} vs interpreted {} at t={t}, x={x:?}, u={u:?}, \
                         z={z:?}, p={params:?}\n{}",
                        native[k],
                        interp[k],
                        super::super::print::to_text(&p, outs[k])
                    );
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 300 * 20 * 8);
    }

    /// Too short a state vector falls back to the interpreter (no read past the end).
    #[cfg(feature = "jit")]
    #[test]
    fn native_code_never_reads_past_short_inputs() {
        let mut p = Pool::new();
        let x3 = p.var(Var::State(3));
        let u = p.var(Var::Input(0));
        let e = p.add(x3, u);
        let mut tape = Tape::new(&p, &[e]).unwrap();
        tape.set_params(&[]);
        assert!(tape.compile_native());
        let mut out = [0.0];
        tape.eval(0.0, &[1.0, 2.0, 3.0, 4.0], &[0.5], &mut out);
        assert_eq!(out, [4.5]);
        tape.eval(0.0, &[1.0], &[0.5], &mut out); // x[3] missing: NaN, as interpreted
        assert!(out[0].is_nan());
        tape.eval(0.0, &[1.0, 2.0, 3.0, 4.0], &[], &mut out); // no input: 0
        assert_eq!(out, [4.0]);
    }
}
