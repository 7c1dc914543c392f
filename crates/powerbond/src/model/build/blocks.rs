//! Signal blocks: the table of block types (a type's name, the keys it accepts and its
//! builder) and building each block into a signal equation, with its states.
//!
//! A new block type is one [`BlockDef`] in [`BLOCKS`] and its builder here: the builder
//! reads its fields through [`BlockIn`], declares its states with
//! [`BlockIn::new_state`] and returns the block's output expression.

use super::ctx::{err, text_of, Ctx, Ref};
use crate::expr::{Func1, LookupTable, Var, E};
use crate::graph::{BlockState, Loc, SignalEq, SymId, SymbolKind};
use crate::spec::{ErrorKind, ItemSpec, ModelError, ModelSpec, Spanned, Value};
use crate::units;

/// The builder of a block: its output expression (states go into [`BlockIn::states`]).
type BlockBuilder = fn(&mut Ctx, &mut BlockIn<'_>) -> Result<E, ModelError>;

/// One signal block type.
pub(super) struct BlockDef {
    /// The type name as written (`gain`).
    pub(super) name: &'static str,
    /// The keys it accepts (besides `description`, which every block accepts).
    pub(super) keys: &'static [&'static str],
    /// Builds it.
    pub(super) build: BlockBuilder,
}

/// Every signal block type, in the order of the messages.
pub(super) const BLOCKS: &[BlockDef] = &[
    BlockDef {
        name: "constant",
        keys: &["value"],
        build: |ctx, blk| blk.need(ctx, "value"),
    },
    BlockDef {
        name: "gain",
        keys: &["input", "k"],
        build: gain,
    },
    BlockDef {
        name: "sum",
        keys: &["inputs", "signs"],
        build: sum,
    },
    BlockDef {
        name: "product",
        keys: &["inputs"],
        build: product,
    },
    BlockDef {
        name: "integrator",
        keys: &["input", "k", "x0"],
        build: integrator,
    },
    BlockDef {
        name: "first_order",
        keys: &["input", "k", "tau", "x0"],
        build: first_order,
    },
    BlockDef {
        name: "second_order",
        keys: &["input", "k", "omega", "frequency", "zeta", "x0", "dx0"],
        build: second_order,
    },
    BlockDef {
        name: "transfer_function",
        keys: &["input", "num", "den"],
        build: transfer_function,
    },
    BlockDef {
        name: "limiter",
        keys: &["input", "min", "max"],
        build: limiter,
    },
    BlockDef {
        name: "step",
        keys: &["t0", "before", "after", "amplitude"],
        build: step,
    },
    BlockDef {
        name: "ramp",
        keys: &["t0", "slope", "offset"],
        build: ramp,
    },
    BlockDef {
        name: "sine",
        keys: &["amplitude", "frequency", "omega", "phase", "offset"],
        build: sine,
    },
    BlockDef {
        name: "chirp",
        keys: &["amplitude", "f0", "f1", "duration", "offset"],
        build: chirp,
    },
    BlockDef {
        name: "table",
        keys: &["x", "y", "input"],
        build: table,
    },
    BlockDef {
        name: "expression",
        keys: &["expr"],
        build: |ctx, blk| blk.need(ctx, "expr"),
    },
];

/// The block type named `t`.
pub(super) fn block_def(t: &str) -> Option<&'static BlockDef> {
    BLOCKS.iter().find(|d| d.name == t)
}

/// The block types for messages.
pub(super) fn block_types() -> String {
    BLOCKS.iter().map(|d| d.name).collect::<Vec<_>>().join(", ")
}

/// What a block builder reads and writes: one block as written, its place, and the
/// states it declares.
pub(super) struct BlockIn<'a> {
    /// The block as written.
    item: &'a ItemSpec,
    /// Its place (in the file).
    loc: Loc,
    floc: &'a dyn Fn(&Loc) -> Loc,
    /// The states the builder declared: (symbol, initial value, derivative).
    states: Vec<(SymId, E, E)>,
}

impl BlockIn<'_> {
    /// The field `key`, placed in the file.
    fn get(&self, key: &str) -> Option<Spanned> {
        self.item.field(key).map(|f| {
            let mut v = f.value.clone();
            v.loc = (self.floc)(&v.loc);
            v
        })
    }

    /// "signal 'X', field 'key'", for messages.
    fn what(&self, key: &str) -> String {
        format!("signal '{}', field '{key}'", self.item.name)
    }

    /// The error of a missing field.
    fn missing(&self, key: &str) -> ModelError {
        err(
            ErrorKind::Missing,
            &self.loc,
            format!(
                "signal block '{}' ({}) needs '{key}'",
                self.item.name, self.item.type_name
            ),
        )
    }

    /// An optional expression field, `default` when absent.
    fn opt(&self, ctx: &mut Ctx, key: &str, default: f64) -> Result<E, ModelError> {
        match self.get(key) {
            Some(v) => ctx.expr(&v, &[], None, &self.what(key)),
            None => Ok(ctx.model.pool.c(default)),
        }
    }

    /// A required expression field.
    fn need(&self, ctx: &mut Ctx, key: &str) -> Result<E, ModelError> {
        match self.get(key) {
            Some(v) => ctx.expr(&v, &[], None, &self.what(key)),
            None => Err(self.missing(key)),
        }
    }

    /// A required list of expressions.
    fn list(&self, ctx: &mut Ctx, key: &str) -> Result<Vec<E>, ModelError> {
        match self.get(key) {
            Some(Spanned {
                value: Value::List(items),
                ..
            }) => {
                let mut v = Vec::new();
                for it in items {
                    let mut it = it.clone();
                    it.loc = (self.floc)(&it.loc);
                    v.push(ctx.expr(&it, &[], None, &self.what(key))?);
                }
                Ok(v)
            }
            Some(v) => Err(err(
                ErrorKind::Type,
                &v.loc,
                format!("{} must be a list", self.what(key)),
            )),
            None => Err(self.missing(key)),
        }
    }

    /// An angular frequency given as `omega` (rad/s) or `frequency` (Hz).
    fn angular(&self, ctx: &mut Ctx) -> Result<E, ModelError> {
        match (self.get("omega"), self.get("frequency")) {
            (Some(v), None) => ctx.expr(&v, &[], None, &self.what("omega")),
            (None, Some(v)) => {
                let f = ctx.expr(&v, &[], None, &self.what("frequency"))?;
                let tp = ctx.model.pool.c(2.0 * std::f64::consts::PI);
                Ok(ctx.model.pool.mul(tp, f))
            }
            _ => Err(err(
                ErrorKind::Missing,
                &self.loc,
                format!(
                    "signal block '{}' ({}) needs one of omega (rad/s), frequency (Hz)",
                    self.item.name, self.item.type_name
                ),
            )),
        }
    }

    /// A new state symbol `block.suffix` and its variable.
    fn new_state(&self, ctx: &mut Ctx, suffix: &str) -> (SymId, E) {
        let s = ctx.model.add_symbol(
            format!("{}.{suffix}", self.item.name),
            SymbolKind::BlockState(ctx.model.block_states.len() + 1000),
        );
        let e = ctx.model.pool.var(Var::Unknown(s));
        (s, e)
    }
}

/// Declare the signal names (each block's output is a symbol named after the block), so
/// that blocks and laws may refer to any signal; returns the symbols in block order.
pub(super) fn declare(
    ctx: &mut Ctx,
    spec: &ModelSpec,
    floc: &dyn Fn(&Loc) -> Loc,
) -> Result<Vec<SymId>, ModelError> {
    let mut block_syms = Vec::new();
    for b in &spec.blocks {
        let s = ctx
            .model
            .add_symbol(b.name.clone(), SymbolKind::Signal(block_syms.len()));
        if ctx.names.contains_key(&b.name) {
            return Err(err(
                ErrorKind::Duplicate,
                &floc(&b.loc),
                format!("the signal '{}' has the name of a parameter", b.name),
            ));
        }
        ctx.names.insert(b.name.clone(), Ref::Sym(s));
        block_syms.push(s);
    }
    Ok(block_syms)
}

/// Build signal block `b`, whose output is the symbol `out`: check its type and keys,
/// run its builder, and add its signal equation and states to the model.
pub(super) fn build_block(
    ctx: &mut Ctx,
    b: &ItemSpec,
    out: SymId,
    floc: &dyn Fn(&Loc) -> Loc,
) -> Result<(), ModelError> {
    let loc = floc(&b.loc);
    let def = block_def(&b.type_name).ok_or_else(|| {
        err(
            ErrorKind::UnknownType,
            &floc(&b.type_loc),
            format!(
                "unknown signal block type '{}' for '{}' (known types: {})",
                b.type_name,
                b.name,
                block_types()
            ),
        )
    })?;
    for f in &b.fields {
        if !def.keys.contains(&f.key.as_str()) && f.key != "description" {
            return Err(err(
                ErrorKind::UnknownKey,
                &floc(&f.key_loc),
                format!(
                    "signal block '{}' ({}) has no field '{}' (expected one of: {})",
                    b.name,
                    b.type_name,
                    f.key,
                    def.keys.join(", ")
                ),
            ));
        }
    }
    let mut blk = BlockIn {
        item: b,
        loc: loc.clone(),
        floc,
        states: Vec::new(),
    };
    let output = (def.build)(ctx, &mut blk)?;
    for (s, x0, d) in blk.states {
        if ctx
            .model
            .pool
            .depends_on(x0, |v| !matches!(v, Var::Param(_)))
        {
            return Err(err(
                ErrorKind::Expression,
                &loc,
                format!(
                    "signal '{}': initial values may only depend on parameters",
                    b.name
                ),
            ));
        }
        ctx.model.block_states.push(BlockState {
            sym: s,
            initial: x0,
            deriv: d,
            block: b.name.clone(),
        });
    }
    ctx.model.signals.push(SignalEq {
        sym: out,
        def: output,
        block: b.name.clone(),
        loc,
    });
    Ok(())
}

/// `k input` (k = 1 by default).
fn gain(ctx: &mut Ctx, blk: &mut BlockIn<'_>) -> Result<E, ModelError> {
    let u = blk.need(ctx, "input")?;
    let k = blk.opt(ctx, "k", 1.0)?;
    Ok(ctx.model.pool.mul(k, u))
}

/// The inputs added or subtracted by `signs` (all `+` by default).
fn sum(ctx: &mut Ctx, blk: &mut BlockIn<'_>) -> Result<E, ModelError> {
    let ins = blk.list(ctx, "inputs")?;
    let signs = match blk.get("signs") {
        Some(v) => text_of(&v, &blk.what("signs"))?,
        None => "+".repeat(ins.len()),
    };
    if signs.chars().count() != ins.len() || signs.chars().any(|c| c != '+' && c != '-') {
        return Err(err(
            ErrorKind::Type,
            &blk.loc,
            format!(
                "signal '{}': 'signs' must have one '+' or '-' per input ({} inputs)",
                blk.item.name,
                ins.len()
            ),
        ));
    }
    let mut acc = ctx.model.pool.c(0.0);
    for (s, x) in signs.chars().zip(ins) {
        acc = if s == '+' {
            ctx.model.pool.add(acc, x)
        } else {
            ctx.model.pool.sub(acc, x)
        };
    }
    Ok(acc)
}

/// The product of the inputs.
fn product(ctx: &mut Ctx, blk: &mut BlockIn<'_>) -> Result<E, ModelError> {
    let ins = blk.list(ctx, "inputs")?;
    Ok(ctx.model.pool.product(&ins))
}

/// State x, x' = k input, x(0) = x0.
fn integrator(ctx: &mut Ctx, blk: &mut BlockIn<'_>) -> Result<E, ModelError> {
    let u = blk.need(ctx, "input")?;
    let k = blk.opt(ctx, "k", 1.0)?;
    let x0 = blk.opt(ctx, "x0", 0.0)?;
    let (s, xe) = blk.new_state(ctx, "x");
    let d = ctx.model.pool.mul(k, u);
    blk.states.push((s, x0, d));
    Ok(xe)
}

/// State x, tau x' = k input - x (a first-order lag).
fn first_order(ctx: &mut Ctx, blk: &mut BlockIn<'_>) -> Result<E, ModelError> {
    let u = blk.need(ctx, "input")?;
    let k = blk.opt(ctx, "k", 1.0)?;
    let tau = blk.need(ctx, "tau")?;
    ctx.check_positive(tau, &blk.loc, &blk.what("tau"), false)?;
    let x0 = blk.opt(ctx, "x0", 0.0)?;
    let (s, xe) = blk.new_state(ctx, "x");
    let pool = &mut ctx.model.pool;
    let ku = pool.mul(k, u);
    let num = pool.sub(ku, xe);
    let d = pool.div(num, tau);
    blk.states.push((s, x0, d));
    Ok(xe)
}

/// States y and dy: y'' = omega^2 (k input - y) - 2 zeta omega y' (omega in rad/s, or `frequency` in Hz).
fn second_order(ctx: &mut Ctx, blk: &mut BlockIn<'_>) -> Result<E, ModelError> {
    let u = blk.need(ctx, "input")?;
    let k = blk.opt(ctx, "k", 1.0)?;
    let w = blk.angular(ctx)?;
    ctx.check_positive(w, &blk.loc, &blk.what("omega"), false)?;
    let z = blk.need(ctx, "zeta")?;
    ctx.check_positive(z, &blk.loc, &blk.what("zeta"), true)?;
    let x0 = blk.opt(ctx, "x0", 0.0)?;
    let dx0 = blk.opt(ctx, "dx0", 0.0)?;
    let (s1, y) = blk.new_state(ctx, "y");
    let (s2, yd) = blk.new_state(ctx, "dy");
    let pool = &mut ctx.model.pool;
    // y'' = w^2 (k u - y) - 2 z w y'
    let w2 = pool.mul(w, w);
    let ku = pool.mul(k, u);
    let e = pool.sub(ku, y);
    let t1 = pool.mul(w2, e);
    let two = pool.c(2.0);
    let zw = pool.mul(z, w);
    let zw2 = pool.mul(two, zw);
    let t2 = pool.mul(zw2, yd);
    let acc = pool.sub(t1, t2);
    blk.states.push((s1, x0, yd));
    blk.states.push((s2, dx0, acc));
    Ok(y)
}

/// A proper transfer function num(s) / den(s) (coefficients from the highest power) in controllable canonical form.
fn transfer_function(ctx: &mut Ctx, blk: &mut BlockIn<'_>) -> Result<E, ModelError> {
    let def: E;
    let u = blk.need(ctx, "input")?;
    let num = blk.list(ctx, "num")?;
    let den = blk.list(ctx, "den")?;
    if den.is_empty() || num.len() > den.len() {
        return Err(err(
            ErrorKind::Type,
            &blk.loc,
            format!(
                "signal '{}': a transfer function needs a denominator at least as long as its numerator (proper), found num {} / den {}",
                blk.item.name,
                num.len(),
                den.len()
            ),
        ));
    }
    let n = den.len() - 1; // order
    let a_n = den[0];
    if ctx.param_value(a_n).is_some() {
        ctx.checks.push(super::ctx::ValueCheck::NonZero(a_n));
    }
    if ctx.param_value(a_n) == Some(0.0) {
        return Err(err(
            ErrorKind::NonPhysical,
            &blk.loc,
            format!(
                "signal '{}': the leading denominator coefficient is zero",
                blk.item.name
            ),
        ));
    }
    // Normalise: a_i / a_n, b_i / a_n, ascending powers.
    let pool = &mut ctx.model.pool;
    let a: Vec<E> = den.iter().rev().map(|&c| pool.div(c, a_n)).collect(); // a[0..=n], a[n] = 1
    let mut bb: Vec<E> = num.iter().rev().map(|&c| pool.div(c, a_n)).collect();
    while bb.len() < n + 1 {
        bb.push(pool.c(0.0));
    }
    if n == 0 {
        def = ctx.model.pool.mul(bb[0], u);
    } else {
        let mut xs = Vec::new();
        for i in 0..n {
            xs.push(blk.new_state(ctx, &format!("x{}", i + 1)));
        }
        let pool = &mut ctx.model.pool;
        // Controllable canonical form: x_i' = x_{i+1}; x_n' = u - sum a_i x_{i+1}
        let mut last = u;
        for i in 0..n {
            let t = pool.mul(a[i], xs[i].1);
            last = pool.sub(last, t);
        }
        for i in 0..n {
            let d = if i + 1 < n { xs[i + 1].1 } else { last };
            let zero = pool.c(0.0);
            blk.states.push((xs[i].0, zero, d));
        }
        // y = sum (b_i - b_n a_i) x_{i+1} + b_n u
        let bn = bb[n];
        let mut y = pool.mul(bn, u);
        for i in 0..n {
            let ba = pool.mul(bn, a[i]);
            let c = pool.sub(bb[i], ba);
            let t = pool.mul(c, xs[i].1);
            y = pool.add(y, t);
        }
        def = y;
    }
    Ok(def)
}

/// The input clamped to [min, max].
fn limiter(ctx: &mut Ctx, blk: &mut BlockIn<'_>) -> Result<E, ModelError> {
    let u = blk.need(ctx, "input")?;
    let lo = blk.need(ctx, "min")?;
    let hi = blk.need(ctx, "max")?;
    if let (Some(l), Some(h)) = (ctx.param_value(lo), ctx.param_value(hi)) {
        ctx.checks.push(super::ctx::ValueCheck::NotAbove(lo, hi));
        if l > h {
            return Err(err(
                ErrorKind::NonPhysical,
                &blk.loc,
                format!("signal '{}': min {l} is above max {h}", blk.item.name),
            ));
        }
    }
    Ok(ctx.model.pool.clamp(u, lo, hi))
}

/// `before` until t0, then `after` (or before + amplitude; 1 by default).
fn step(ctx: &mut Ctx, blk: &mut BlockIn<'_>) -> Result<E, ModelError> {
    let t0 = blk.opt(ctx, "t0", 0.0)?;
    let before = blk.opt(ctx, "before", 0.0)?;
    let after = match (blk.get("after"), blk.get("amplitude")) {
        (Some(v), None) => ctx.expr(&v, &[], None, &blk.what("after"))?,
        (None, Some(v)) => {
            let a = ctx.expr(&v, &[], None, &blk.what("amplitude"))?;
            ctx.model.pool.add(before, a)
        }
        (None, None) => ctx.model.pool.c(1.0),
        (Some(_), Some(_)) => {
            return Err(err(
                ErrorKind::Duplicate,
                &blk.loc,
                format!(
                    "signal '{}': give 'after' or 'amplitude', not both",
                    blk.item.name
                ),
            ))
        }
    };
    let pool = &mut ctx.model.pool;
    let t = pool.time();
    let arg = pool.sub(t, t0);
    // At exactly t0 the value is `after` too (if_pos(0) picks `before`; the
    // difference is a single instant).
    Ok(pool.if_pos(arg, after, before))
}

/// offset + slope max(t - t0, 0).
fn ramp(ctx: &mut Ctx, blk: &mut BlockIn<'_>) -> Result<E, ModelError> {
    let t0 = blk.opt(ctx, "t0", 0.0)?;
    let slope = blk.need(ctx, "slope")?;
    let off = blk.opt(ctx, "offset", 0.0)?;
    let pool = &mut ctx.model.pool;
    let t = pool.time();
    let dt = pool.sub(t, t0);
    let zero = pool.c(0.0);
    let m = pool.max(dt, zero);
    let r = pool.mul(slope, m);
    Ok(pool.add(off, r))
}

/// offset + amplitude sin(omega t + phase) (omega in rad/s, or `frequency` in Hz).
fn sine(ctx: &mut Ctx, blk: &mut BlockIn<'_>) -> Result<E, ModelError> {
    let a = blk.opt(ctx, "amplitude", 1.0)?;
    let w = blk.angular(ctx)?;
    let ph = blk.opt(ctx, "phase", 0.0)?;
    let off = blk.opt(ctx, "offset", 0.0)?;
    let pool = &mut ctx.model.pool;
    let t = pool.time();
    let wt = pool.mul(w, t);
    let arg = pool.add(wt, ph);
    let s = pool.f1(Func1::Sin, arg);
    let as_ = pool.mul(a, s);
    Ok(pool.add(off, as_))
}

/// A linear sweep from f0 to f1 (Hz) over `duration`, then f1: offset + amplitude sin(2 pi (f0 tc + (f1 - f0) tc^2 / (2 T) + f1 (t - tc))), tc = min(t, T).
fn chirp(ctx: &mut Ctx, blk: &mut BlockIn<'_>) -> Result<E, ModelError> {
    let a = blk.opt(ctx, "amplitude", 1.0)?;
    let f0 = blk.need(ctx, "f0")?;
    let f1 = blk.need(ctx, "f1")?;
    let dur = blk.need(ctx, "duration")?;
    ctx.check_positive(dur, &blk.loc, &blk.what("duration"), false)?;
    let off = blk.opt(ctx, "offset", 0.0)?;
    let pool = &mut ctx.model.pool;
    let t = pool.time();
    // phase = 2 pi (f0 tc + (f1 - f0) tc^2 / (2 T)) + 2 pi f1 (t - tc), tc = min(t, T)
    let tc = pool.min(t, dur);
    let df = pool.sub(f1, f0);
    let tc2 = pool.mul(tc, tc);
    let two = pool.c(2.0);
    let twot = pool.mul(two, dur);
    let q = pool.div(tc2, twot);
    let dq = pool.mul(df, q);
    let f0t = pool.mul(f0, tc);
    let ph1 = pool.add(f0t, dq);
    let rest = pool.sub(t, tc);
    let f1r = pool.mul(f1, rest);
    let ph = pool.add(ph1, f1r);
    let tp = pool.c(2.0 * std::f64::consts::PI);
    let arg = pool.mul(tp, ph);
    let s = pool.f1(Func1::Sin, arg);
    let as_ = pool.mul(a, s);
    Ok(pool.add(off, as_))
}

/// Linear interpolation in (x, y) of `input` (time by default), constant beyond the ends.
fn table(ctx: &mut Ctx, blk: &mut BlockIn<'_>) -> Result<E, ModelError> {
    let nums = |key: &str| -> Result<Vec<f64>, ModelError> {
        match blk.get(key) {
            Some(Spanned {
                value: Value::List(items),
                loc: l,
            }) => items
                .iter()
                .map(|it| match &it.value {
                    Value::Number(x) if x.is_finite() => Ok(*x),
                    Value::Text(s) => units::parse_quantity(s).map(|q| q.value).map_err(|e| {
                        err(
                            ErrorKind::Unit,
                            &(blk.floc)(&it.loc),
                            format!("{}: {e}", blk.what(key)),
                        )
                    }),
                    _ => Err(err(
                        ErrorKind::Type,
                        &(blk.floc)(&l),
                        format!("{} must be a list of numbers", blk.what(key)),
                    )),
                })
                .collect(),
            Some(v) => Err(err(
                ErrorKind::Type,
                &v.loc,
                format!("{} must be a list of numbers", blk.what(key)),
            )),
            None => Err(err(
                ErrorKind::Missing,
                &blk.loc,
                format!("signal block '{}' (table) needs '{key}'", blk.item.name),
            )),
        }
    };
    let x = nums("x")?;
    let y = nums("y")?;
    if x.len() != y.len() || x.is_empty() {
        return Err(err(
            ErrorKind::Type,
            &blk.loc,
            format!(
                "signal '{}': x and y must be non-empty and of equal length ({} vs {})",
                blk.item.name,
                x.len(),
                y.len()
            ),
        ));
    }
    if x.windows(2).any(|w| w[1] <= w[0]) {
        return Err(err(
            ErrorKind::NonPhysical,
            &blk.loc,
            format!(
                "signal '{}': the x values of a table must be strictly increasing",
                blk.item.name
            ),
        ));
    }
    let arg = match blk.get("input") {
        Some(v) => ctx.expr(&v, &[], None, &blk.what("input"))?,
        None => ctx.model.pool.time(),
    };
    let t = ctx.model.pool.add_table(LookupTable { x, y });
    Ok(ctx.model.pool.table_lookup(t, arg))
}

/// Most signal blocks a chain may stack (`s2` computed from `s1`, computed from `s0`,
/// ...) before its output is used: the passes over the equations (units, dimensions,
/// the substitution into the laws) follow such a chain recursively, so the limit keeps
/// them well inside a thread's stack (2 MB for a sweep's workers).
pub const MAX_SIGNAL_DEPTH: usize = 500;

/// Refuse a chain of signal blocks longer than [`MAX_SIGNAL_DEPTH`], naming the block
/// where it passes the limit. A walk with its own stack (a 30,000-long chain must be an
/// error, not a stack overflow); a cycle is left to the causality check, which names it.
pub(super) fn check_depth(model: &crate::graph::Model) -> Result<(), ModelError> {
    let n = model.signals.len();
    // signal number of each symbol that is a block output
    let signal_of = |s: u32| -> Option<usize> {
        match model.symbols.get(s as usize).map(|y| &y.kind) {
            Some(SymbolKind::Signal(j)) if *j < n => Some(*j),
            _ => None,
        }
    };
    let deps = |j: usize| -> Vec<usize> {
        model
            .pool
            .vars_of(&[model.signals[j].def])
            .into_iter()
            .filter_map(|v| match v {
                Var::Unknown(s) => signal_of(s),
                _ => None,
            })
            .filter(|&k| k != j)
            .collect()
    };
    let mut state = vec![0u8; n]; // 0 new, 1 on the stack, 2 done
    let mut depth = vec![0usize; n];
    let mut stack: Vec<(usize, Vec<usize>, usize)> = Vec::new();
    for root in 0..n {
        if state[root] != 0 {
            continue;
        }
        state[root] = 1;
        stack.push((root, deps(root), 0));
        while let Some(top) = stack.last_mut() {
            if top.2 < top.1.len() {
                let j = top.1[top.2];
                top.2 += 1;
                if state[j] == 0 {
                    state[j] = 1;
                    let d = deps(j);
                    stack.push((j, d, 0));
                }
            } else {
                let i = top.0;
                let d = 1 + top
                    .1
                    .iter()
                    .filter(|&&j| state[j] == 2)
                    .map(|&j| depth[j])
                    .max()
                    .unwrap_or(0);
                if d > MAX_SIGNAL_DEPTH {
                    let sig = &model.signals[i];
                    return Err(ModelError::new(
                        ErrorKind::Expression,
                        sig.loc.clone(),
                        format!(
                            "signal '{}' is computed through a chain of more than {MAX_SIGNAL_DEPTH} signal blocks, each from the next; shorten the chain",
                            sig.block
                        ),
                    ));
                }
                depth[i] = d;
                state[i] = 2;
                stack.pop();
            }
        }
    }
    Ok(())
}
