//! C expressions and statements from the expression IR: every node used more than once
//! (or nested too deeply) becomes a named temporary, the others are written inline.

use crate::expr::{Func1, Func2, FxHashMap, FxHashSet, Node, Pool, Var, E};
use std::fmt::Write as _;

/// Nesting depth beyond which an inline sub-expression becomes a temporary (keeps lines
/// short and the printer's recursion shallow).
const MAX_INLINE_DEPTH: u32 = 16;

/// How the leaves of an expression are written in C.
pub(crate) struct Leaves<'a> {
    /// C identifier of each state's local copy.
    pub state: &'a [String],
    /// C identifier of each parameter's local copy.
    pub param: &'a [String],
    /// C identifier of each loop unknown's local copy.
    pub loops: &'a [String],
    /// Parameter-only sub-expressions computed once per parameter set: node -> index in
    /// the model's cache `m->c`.
    pub cache: &'a FxHashMap<E, usize>,
    /// Read parameters from `m->p[i]` directly instead of local copies (the prologue,
    /// where derived parameters change while it runs).
    pub params_live: bool,
}

/// A C literal for a double.
pub(crate) fn lit(v: f64) -> String {
    if v.is_nan() {
        "NAN".into()
    } else if v.is_infinite() {
        if v > 0.0 {
            "INFINITY".into()
        } else {
            "(-INFINITY)".into()
        }
    } else {
        let s = format!("{v:?}");
        if v < 0.0 {
            format!("({s})")
        } else {
            s
        }
    }
}

/// The generated statements of one function body and what they used.
pub(crate) struct Body {
    /// Declarations of the leaves used, then the temporaries, then the assignments.
    pub text: String,
    /// Lookup tables used (pool indices).
    pub tables: FxHashSet<u32>,
}

/// The statements computing `roots` into the C lvalues `dest` (same length).
pub(crate) fn body(pool: &Pool, leaves: &Leaves<'_>, roots: &[E], dest: &[String]) -> Body {
    // The nodes to write: reachable from the roots without entering cached nodes.
    let stop = |e: E| leaves.cache.contains_key(&e);
    let mut seen: FxHashSet<E> = FxHashSet::default();
    let mut stack: Vec<E> = Vec::new();
    for &r in roots {
        if seen.insert(r) {
            stack.push(r);
        }
    }
    let mut order = Vec::new();
    while let Some(e) = stack.pop() {
        order.push(e);
        if stop(e) {
            continue;
        }
        for &c in pool.children(e).as_slice() {
            if seen.insert(c) {
                stack.push(c);
            }
        }
    }
    order.sort_unstable();
    let mut uses: FxHashMap<E, u32> = FxHashMap::default();
    for &e in &order {
        if stop(e) {
            continue;
        }
        for &c in pool.children(e).as_slice() {
            *uses.entry(c).or_insert(0) += 1;
        }
    }
    for &r in roots {
        *uses.entry(r).or_insert(0) += 1;
    }
    let simple = |e: E| stop(e) || matches!(pool.node(e), Node::Const(_) | Node::Var(_));
    // Temporaries: used twice or more, or nested too deep.
    let mut temp: FxHashMap<E, String> = FxHashMap::default();
    let mut depth: FxHashMap<E, u32> = FxHashMap::default();
    let mut n_temp = 0usize;
    let mut temps_in_order = Vec::new();
    for &e in &order {
        if simple(e) {
            depth.insert(e, 0);
            continue;
        }
        let d = 1 + pool
            .children(e)
            .as_slice()
            .iter()
            .map(|c| depth.get(c).copied().unwrap_or(0))
            .max()
            .unwrap_or(0);
        if uses.get(&e).copied().unwrap_or(0) > 1 || d > MAX_INLINE_DEPTH {
            temp.insert(e, format!("w{n_temp}"));
            n_temp += 1;
            temps_in_order.push(e);
            depth.insert(e, 0);
        } else {
            depth.insert(e, d);
        }
    }
    let mut p = Printer {
        pool,
        leaves,
        temp: &temp,
        tables: FxHashSet::default(),
        vars: FxHashSet::default(),
    };
    let mut stmts = String::new();
    for &e in &temps_in_order {
        let rhs = p.formula(e);
        let _ = writeln!(stmts, "    const double {} = {};", temp[&e], rhs);
    }
    for (r, d) in roots.iter().zip(dest) {
        let v = p.operand(*r);
        let _ = writeln!(stmts, "    {d} = {v};");
    }
    // Declarations of the leaves used, in variable order.
    let mut vars: Vec<Var> = p.vars.iter().copied().collect();
    vars.sort_unstable();
    let mut text = String::new();
    for v in vars {
        let _ = match v {
            Var::State(i) => writeln!(
                text,
                "    const double {} = x[{i}];",
                leaves.state[i as usize]
            ),
            Var::Param(i) if !leaves.params_live => {
                writeln!(
                    text,
                    "    const double {} = m->p[{i}];",
                    leaves.param[i as usize]
                )
            }
            Var::Loop(i) => writeln!(
                text,
                "    const double {} = z[{i}];",
                leaves.loops[i as usize]
            ),
            _ => Ok(()),
        };
    }
    text.push_str(&stmts);
    Body {
        text,
        tables: p.tables,
    }
}

struct Printer<'a> {
    pool: &'a Pool,
    leaves: &'a Leaves<'a>,
    temp: &'a FxHashMap<E, String>,
    tables: FxHashSet<u32>,
    vars: FxHashSet<Var>,
}

impl Printer<'_> {
    /// `e` as an operand: a name, a literal or a parenthesised formula.
    fn operand(&mut self, e: E) -> String {
        if let Some(k) = self.leaves.cache.get(&e) {
            return format!("m->c[{k}]");
        }
        if let Some(n) = self.temp.get(&e) {
            return n.clone();
        }
        match self.pool.node(e) {
            Node::Const(b) => lit(f64::from_bits(b)),
            Node::Var(v) => {
                self.vars.insert(v);
                match v {
                    Var::Time => "t".into(),
                    Var::State(i) => self.leaves.state[i as usize].clone(),
                    Var::Param(i) if self.leaves.params_live => format!("m->p[{i}]"),
                    Var::Param(i) => self.leaves.param[i as usize].clone(),
                    Var::Loop(i) => self.leaves.loops[i as usize].clone(),
                    // (refused before code generation)
                    Var::Input(_) | Var::Unknown(_) => "NAN".into(),
                }
            }
            _ => {
                let f = self.formula(e);
                if f.ends_with(')') && !f.starts_with('(') && !f.contains(' ') {
                    f
                } else {
                    format!("({f})")
                }
            }
        }
    }

    /// The formula of a non-leaf node (without outer parentheses).
    fn formula(&mut self, e: E) -> String {
        match self.pool.node(e) {
            Node::Const(_) | Node::Var(_) => self.operand(e),
            Node::Add(a, b) => {
                let neg = |p: &Pool, x: E| match p.node(x) {
                    Node::F1(Func1::Neg, i) => Some(i),
                    _ => None,
                };
                // a + (-b) is written a - b (how the pool stores differences)
                if !self.temp.contains_key(&b) && !self.leaves.cache.contains_key(&b) {
                    if let Some(ib) = neg(self.pool, b) {
                        return format!("{} - {}", self.operand(a), self.operand(ib));
                    }
                }
                if !self.temp.contains_key(&a) && !self.leaves.cache.contains_key(&a) {
                    if let Some(ia) = neg(self.pool, a) {
                        return format!("{} - {}", self.operand(b), self.operand(ia));
                    }
                }
                format!("{} + {}", self.operand(a), self.operand(b))
            }
            Node::Mul(a, b) => format!("{} * {}", self.operand(a), self.operand(b)),
            Node::Div(a, b) => format!("{} / {}", self.operand(a), self.operand(b)),
            Node::Pow(a, b) => format!("pow({}, {})", self.operand(a), self.operand(b)),
            Node::F1(f, a) => {
                let x = self.operand(a);
                match f {
                    Func1::Neg => format!("-{x}"),
                    Func1::Sin => format!("sin({x})"),
                    Func1::Cos => format!("cos({x})"),
                    Func1::Tan => format!("tan({x})"),
                    Func1::Exp => format!("exp({x})"),
                    Func1::Ln => format!("log({x})"),
                    Func1::Sqrt => format!("sqrt({x})"),
                    Func1::Abs => format!("fabs({x})"),
                    Func1::Sign => format!("pb_sign({x})"),
                    Func1::Tanh => format!("tanh({x})"),
                    Func1::Atan => format!("atan({x})"),
                    Func1::Asin => format!("asin({x})"),
                    Func1::Acos => format!("acos({x})"),
                    Func1::Sinh => format!("sinh({x})"),
                    Func1::Cosh => format!("cosh({x})"),
                    Func1::Step => format!("pb_step({x})"),
                }
            }
            Node::F2(f, a, b) => {
                let (x, y) = (self.operand(a), self.operand(b));
                match f {
                    Func2::Max => format!("fmax({x}, {y})"),
                    Func2::Min => format!("fmin({x}, {y})"),
                    Func2::Atan2 => format!("atan2({x}, {y})"),
                    Func2::Sroot => format!("pb_sroot({x}, {y})"),
                }
            }
            Node::Clamp(a, b, c) => format!(
                "pb_clamp({}, {}, {})",
                self.operand(a),
                self.operand(b),
                self.operand(c)
            ),
            Node::IfPos(c, a, b) => format!(
                "{} > 0.0 ? {} : {}",
                self.operand(c),
                self.operand(a),
                self.operand(b)
            ),
            Node::Table(t, a) => {
                self.tables.insert(t);
                format!(
                    "pb_table(tab{t}_x, tab{t}_y, {}, {})",
                    self.pool.table(t).x.len().min(self.pool.table(t).y.len()),
                    self.operand(a)
                )
            }
        }
    }
}
