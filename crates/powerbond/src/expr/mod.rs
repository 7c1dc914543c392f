//! The expression IR: a hash-consed DAG of scalar expressions.
//!
//! Every constitutive law, junction equation and signal block of a model becomes an
//! expression in one [`Pool`]. Identical sub-expressions are stored once (hash-consing),
//! so common sub-expressions are shared automatically. A node's children always have
//! smaller ids than the node itself, which gives a topological order for free: every
//! whole-graph pass (derivative, substitution, evaluation) walks ids in increasing order
//! and needs no recursion.
//!
//! From one representation the project gets readable state equations
//! ([printers](mod@print)), exact symbolic Jacobians ([`Pool::diff`]), sparsity patterns
//! ([`Pool::state_deps`]) and a flat, allocation-free evaluator ([`tape::Tape`]).

mod diff;
#[cfg(feature = "jit")]
mod jit;
pub mod parse;
pub mod print;
pub mod tape;

/// The pool's maps and sets, keyed by small integers and nodes, hash with rustc's fast,
/// non-cryptographic "Fx" hash (the `rustc-hash` crate): compilation is dominated by these
/// look-ups, and model files are not an adversary that needs SipHash's flood resistance.
pub(crate) use rustc_hash::{FxHashMap, FxHashSet};
use std::collections::HashMap;

/// An empty [`FxHashMap`] with room for `n` entries.
pub(crate) fn fx_map<K, V>(n: usize) -> FxHashMap<K, V> {
    FxHashMap::with_capacity_and_hasher(n, Default::default())
}

/// Handle of an expression node in a [`Pool`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct E(pub(crate) u32);

impl E {
    /// The node's index in its pool.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A leaf variable of an expression.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum Var {
    /// Simulation time t (s).
    Time,
    /// State number i of the compiled system.
    State(u32),
    /// Parameter number i (its value is set per run, so sweeps need no recompilation).
    Param(u32),
    /// An unknown of an algebraic loop, only during compilation.
    Unknown(u32),
    /// An external input number i (used for linearisation about an operating point).
    Input(u32),
    /// Unknown i of a nonlinear algebraic loop, solved by Newton at each evaluation.
    Loop(u32),
}

/// Functions of one argument.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Func1 {
    /// -x
    Neg,
    /// sin x (x in rad)
    Sin,
    /// cos x
    Cos,
    /// tan x
    Tan,
    /// e^x
    Exp,
    /// natural logarithm
    Ln,
    /// square root
    Sqrt,
    /// |x|
    Abs,
    /// sign x (-1, 0, 1)
    Sign,
    /// tanh x
    Tanh,
    /// atan x
    Atan,
    /// asin x
    Asin,
    /// acos x
    Acos,
    /// sinh x
    Sinh,
    /// cosh x
    Cosh,
    /// Heaviside step: 1 for x >= 0, else 0.
    Step,
}

/// Functions of two arguments.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Func2 {
    /// max(a, b)
    Max,
    /// min(a, b)
    Min,
    /// atan2(y, x)
    Atan2,
    /// Regularised signed square root `sroot(x, d) = x / (x^2 + d^2)^(1/4)`:
    /// tends to sign(x) sqrt(|x|) for |x| >> d and has the finite slope 1/sqrt(d) at 0.
    Sroot,
}

/// One node of the DAG.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A constant, stored as its bit pattern so nodes can be hashed.
    Const(u64),
    /// A leaf variable.
    Var(Var),
    /// a + b
    Add(E, E),
    /// a * b
    Mul(E, E),
    /// a / b
    Div(E, E),
    /// a ^ b
    Pow(E, E),
    /// f(a)
    F1(Func1, E),
    /// f(a, b)
    F2(Func2, E, E),
    /// clamp(x, lo, hi)
    Clamp(E, E, E),
    /// if c > 0 then a else b
    IfPos(E, E, E),
    /// Piecewise-linear table lookup (table index into the pool, argument), held
    /// constant beyond the end points.
    Table(u32, E),
}

/// A piecewise-linear table y(x) with strictly increasing abscissae.
#[derive(Clone, Debug, PartialEq)]
pub struct LookupTable {
    /// Abscissae, strictly increasing.
    pub x: Vec<f64>,
    /// Ordinates, same length as `x`.
    pub y: Vec<f64>,
}

impl LookupTable {
    /// Linear interpolation, constant extrapolation.
    pub fn eval(&self, v: f64) -> f64 {
        // (lengths and order are checked where tables are read; the min and the clamp
        // below keep a hand-built table from indexing out of bounds)
        let n = self.x.len().min(self.y.len());
        if n == 0 {
            return 0.0;
        }
        if v.is_nan() {
            return f64::NAN; // (also keeps the search below from an empty prefix)
        }
        if v <= self.x[0] {
            return self.y[0];
        }
        if v >= self.x[n - 1] {
            return self.y[n - 1];
        }
        let k = self.x[..n].partition_point(|&xi| xi <= v).clamp(1, n - 1);
        let (x0, x1, y0, y1) = (self.x[k - 1], self.x[k], self.y[k - 1], self.y[k]);
        y0 + (y1 - y0) * (v - x0) / (x1 - x0)
    }

    /// Slope dy/dx at v (0 outside the table).
    pub fn slope(&self, v: f64) -> f64 {
        let n = self.x.len().min(self.y.len());
        if v.is_nan() {
            return f64::NAN;
        }
        if n < 2 || v < self.x[0] || v >= self.x[n - 1] {
            return 0.0;
        }
        let k = self.x[..n].partition_point(|&xi| xi <= v).clamp(1, n - 1);
        (self.y[k] - self.y[k - 1]) / (self.x[k] - self.x[k - 1])
    }
}

/// The arena that owns every expression node of a model.
#[derive(Clone, Debug, Default)]
pub struct Pool {
    nodes: Vec<Node>,
    map: FxHashMap<Node, E>,
    tables: Vec<LookupTable>,
    /// Slope tables created by [`Pool::diff`] for table nodes: table index -> slope table index.
    slope_tables: HashMap<u32, u32>,
    names: HashMap<Var, String>,
}

impl Pool {
    /// An empty pool.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when the pool holds no node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node behind a handle.
    pub fn node(&self, e: E) -> Node {
        self.nodes[e.index()]
    }

    /// A table by index.
    pub fn table(&self, i: u32) -> &LookupTable {
        &self.tables[i as usize]
    }

    /// Register a lookup table; returns its index.
    pub fn add_table(&mut self, t: LookupTable) -> u32 {
        self.tables.push(t);
        (self.tables.len() - 1) as u32
    }

    /// Give a variable a display name (used by the printers).
    pub fn set_name(&mut self, v: Var, name: impl Into<String>) {
        self.names.insert(v, name.into());
    }

    /// The display name of a variable.
    pub fn var_name(&self, v: Var) -> String {
        if let Some(n) = self.names.get(&v) {
            return n.clone();
        }
        match v {
            Var::Time => "t".into(),
            Var::State(i) => format!("x{i}"),
            Var::Param(i) => format!("p{i}"),
            Var::Unknown(i) => format!("z{i}"),
            Var::Input(i) => format!("u{i}"),
            Var::Loop(i) => format!("w{i}"),
        }
    }

    fn intern(&mut self, n: Node) -> E {
        if let Some(&e) = self.map.get(&n) {
            return e;
        }
        let e = E(self.nodes.len() as u32);
        self.nodes.push(n);
        self.map.insert(n, e);
        e
    }

    /// The constant value of a node, if it is a constant.
    pub fn as_const(&self, e: E) -> Option<f64> {
        match self.node(e) {
            Node::Const(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }

    /// True when `e` is the constant `v`.
    pub fn is_const(&self, e: E, v: f64) -> bool {
        self.as_const(e) == Some(v)
    }

    /// A constant.
    pub fn c(&mut self, v: f64) -> E {
        // Normalise -0.0 to 0.0 so that both hash alike.
        let v = if v == 0.0 { 0.0 } else { v };
        self.intern(Node::Const(v.to_bits()))
    }

    /// A variable leaf.
    pub fn var(&mut self, v: Var) -> E {
        self.intern(Node::Var(v))
    }

    /// The time variable.
    pub fn time(&mut self) -> E {
        self.var(Var::Time)
    }

    /// a + b
    pub fn add(&mut self, a: E, b: E) -> E {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.c(x + y),
            (Some(0.0), None) => return b,
            (None, Some(0.0)) => return a,
            _ => {}
        }
        // a + (-a) = 0
        if let Node::F1(Func1::Neg, inner) = self.node(b) {
            if inner == a {
                return self.c(0.0);
            }
        }
        if let Node::F1(Func1::Neg, inner) = self.node(a) {
            if inner == b {
                return self.c(0.0);
            }
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Add(a, b))
    }

    /// a - b
    pub fn sub(&mut self, a: E, b: E) -> E {
        if a == b {
            return self.c(0.0);
        }
        let nb = self.neg(b);
        self.add(a, nb)
    }

    /// Sum of many terms.
    pub fn sum(&mut self, terms: &[E]) -> E {
        let mut acc = self.c(0.0);
        for &t in terms {
            acc = self.add(acc, t);
        }
        acc
    }

    /// -a
    pub fn neg(&mut self, a: E) -> E {
        match self.node(a) {
            Node::Const(b) => self.c(-f64::from_bits(b)),
            Node::F1(Func1::Neg, inner) => inner,
            _ => self.intern(Node::F1(Func1::Neg, a)),
        }
    }

    /// a * b
    pub fn mul(&mut self, a: E, b: E) -> E {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.c(x * y),
            (Some(0.0), _) => return a,
            (_, Some(0.0)) => return b,
            (Some(1.0), _) => return b,
            (_, Some(1.0)) => return a,
            (Some(-1.0), _) => return self.neg(b),
            (_, Some(-1.0)) => return self.neg(a),
            _ => {}
        }
        // Pull negations (and negative constant factors) out so that -a * b, a * -b
        // and (-2) * x / -(2 * x) share a node.
        if let Some(x) = self.as_const(a) {
            if x < 0.0 {
                let pa = self.c(-x);
                let m = self.mul(pa, b);
                return self.neg(m);
            }
        }
        if let Some(y) = self.as_const(b) {
            if y < 0.0 {
                let pb = self.c(-y);
                let m = self.mul(a, pb);
                return self.neg(m);
            }
        }
        if let Node::F1(Func1::Neg, ia) = self.node(a) {
            let m = self.mul(ia, b);
            return self.neg(m);
        }
        if let Node::F1(Func1::Neg, ib) = self.node(b) {
            let m = self.mul(a, ib);
            return self.neg(m);
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Mul(a, b))
    }

    /// Product of many factors.
    pub fn product(&mut self, factors: &[E]) -> E {
        let mut acc = self.c(1.0);
        for &f in factors {
            acc = self.mul(acc, f);
        }
        acc
    }

    /// a / b
    pub fn div(&mut self, a: E, b: E) -> E {
        match (self.as_const(a), self.as_const(b)) {
            (_, Some(0.0)) => {}
            (Some(x), Some(y)) => return self.c(x / y),
            (Some(0.0), _) => return a,
            (_, Some(1.0)) => return a,
            (_, Some(-1.0)) => return self.neg(a),
            _ => {}
        }
        if a == b {
            return self.c(1.0);
        }
        if let Node::F1(Func1::Neg, ia) = self.node(a) {
            let d = self.div(ia, b);
            return self.neg(d);
        }
        if let Node::F1(Func1::Neg, ib) = self.node(b) {
            let d = self.div(a, ib);
            return self.neg(d);
        }
        self.intern(Node::Div(a, b))
    }

    /// a ^ b
    pub fn pow(&mut self, a: E, b: E) -> E {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.c(x.powf(y)),
            (_, Some(1.0)) => return a,
            (_, Some(0.0)) => return self.c(1.0),
            (_, Some(-1.0)) => {
                let one = self.c(1.0);
                return self.div(one, a);
            }
            _ => {}
        }
        self.intern(Node::Pow(a, b))
    }

    /// a ^ n for a constant exponent.
    pub fn powf(&mut self, a: E, n: f64) -> E {
        let n = self.c(n);
        self.pow(a, n)
    }

    /// a function of one argument.
    pub fn f1(&mut self, f: Func1, a: E) -> E {
        if f == Func1::Neg {
            return self.neg(a);
        }
        if let Some(x) = self.as_const(a) {
            return self.c(eval_f1(f, x));
        }
        match (f, self.node(a)) {
            (Func1::Abs, Node::F1(Func1::Neg, inner)) => return self.f1(Func1::Abs, inner),
            (Func1::Abs, Node::F1(Func1::Abs, _)) => return a,
            _ => {}
        }
        self.intern(Node::F1(f, a))
    }

    /// a function of two arguments.
    pub fn f2(&mut self, f: Func2, a: E, b: E) -> E {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.c(eval_f2(f, x, y));
        }
        if a == b && matches!(f, Func2::Max | Func2::Min) {
            return a;
        }
        self.intern(Node::F2(f, a, b))
    }

    /// max(a, b)
    pub fn max(&mut self, a: E, b: E) -> E {
        self.f2(Func2::Max, a, b)
    }

    /// min(a, b)
    pub fn min(&mut self, a: E, b: E) -> E {
        self.f2(Func2::Min, a, b)
    }

    /// clamp(x, lo, hi)
    pub fn clamp(&mut self, x: E, lo: E, hi: E) -> E {
        if let (Some(v), Some(l), Some(h)) =
            (self.as_const(x), self.as_const(lo), self.as_const(hi))
        {
            return self.c(clamp(v, l, h));
        }
        self.intern(Node::Clamp(x, lo, hi))
    }

    /// if c > 0 then a else b
    pub fn if_pos(&mut self, c: E, a: E, b: E) -> E {
        if let Some(v) = self.as_const(c) {
            return if v > 0.0 { a } else { b };
        }
        if a == b {
            return a;
        }
        self.intern(Node::IfPos(c, a, b))
    }

    /// A table lookup.
    pub fn table_lookup(&mut self, table: u32, arg: E) -> E {
        if let Some(v) = self.as_const(arg) {
            let y = self.tables[table as usize].eval(v);
            return self.c(y);
        }
        self.intern(Node::Table(table, arg))
    }

    /// Children of a node, in order.
    pub fn children(&self, e: E) -> Children {
        let mut c = Children {
            items: [E(0); 3],
            len: 0,
        };
        let mut push = |x: E| {
            c.items[c.len] = x;
            c.len += 1;
        };
        match self.node(e) {
            Node::Const(_) | Node::Var(_) => {}
            Node::Add(a, b) | Node::Mul(a, b) | Node::Div(a, b) | Node::Pow(a, b) => {
                push(a);
                push(b)
            }
            Node::F2(_, a, b) => {
                push(a);
                push(b)
            }
            Node::F1(_, a) | Node::Table(_, a) => push(a),
            Node::Clamp(a, b, d) | Node::IfPos(a, b, d) => {
                push(a);
                push(b);
                push(d)
            }
        }
        c
    }

    /// All nodes reachable from `roots`, in increasing id (topological) order.
    ///
    /// The cost is proportional to the number of nodes reached (a hash set marks them),
    /// not to the size of the pool: compilation calls this once per symbol, derivative
    /// and state, so a pool-sized mark vector would make it quadratic in the model size.
    pub fn reachable(&self, roots: &[E]) -> Vec<E> {
        let mut seen: FxHashSet<E> = FxHashSet::default();
        let mut stack: Vec<E> = Vec::new();
        let mut out = Vec::new();
        for &r in roots {
            if seen.insert(r) {
                stack.push(r);
            }
        }
        while let Some(e) = stack.pop() {
            out.push(e);
            for &c in self.children(e).as_slice() {
                if seen.insert(c) {
                    stack.push(c);
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// The variables an expression depends on, sorted.
    pub fn vars_of(&self, roots: &[E]) -> Vec<Var> {
        let mut vs: Vec<Var> = self
            .reachable(roots)
            .into_iter()
            .filter_map(|e| match self.node(e) {
                Node::Var(v) => Some(v),
                _ => None,
            })
            .collect();
        vs.sort_unstable();
        vs.dedup();
        vs
    }

    /// Indices of the states an expression depends on, sorted.
    pub fn state_deps(&self, e: E) -> Vec<u32> {
        self.vars_of(&[e])
            .into_iter()
            .filter_map(|v| match v {
                Var::State(i) => Some(i),
                _ => None,
            })
            .collect()
    }

    /// True when `e` depends on any variable for which `pred` holds.
    pub fn depends_on(&self, e: E, pred: impl Fn(Var) -> bool) -> bool {
        self.vars_of(&[e]).into_iter().any(pred)
    }

    /// Replace variables: `f(v)` gives the replacement of `v` (or `None` to keep it).
    /// Works bottom-up over the DAG, so shared nodes are rebuilt once.
    pub fn subst(&mut self, roots: &[E], f: &mut dyn FnMut(&mut Pool, Var) -> Option<E>) -> Vec<E> {
        let order = self.reachable(roots);
        let mut map: FxHashMap<E, E> = fx_map(order.len());
        for e in order {
            let n = self.node(e);
            let m = |x: E| map[&x];
            let new = match n {
                Node::Const(_) => e,
                Node::Var(v) => f(self, v).unwrap_or(e),
                Node::Add(a, b) => {
                    let (a, b) = (m(a), m(b));
                    self.add(a, b)
                }
                Node::Mul(a, b) => {
                    let (a, b) = (m(a), m(b));
                    self.mul(a, b)
                }
                Node::Div(a, b) => {
                    let (a, b) = (m(a), m(b));
                    self.div(a, b)
                }
                Node::Pow(a, b) => {
                    let (a, b) = (m(a), m(b));
                    self.pow(a, b)
                }
                Node::F1(g, a) => {
                    let a = m(a);
                    self.f1(g, a)
                }
                Node::F2(g, a, b) => {
                    let (a, b) = (m(a), m(b));
                    self.f2(g, a, b)
                }
                Node::Clamp(a, b, c) => {
                    let (a, b, c) = (m(a), m(b), m(c));
                    self.clamp(a, b, c)
                }
                Node::IfPos(a, b, c) => {
                    let (a, b, c) = (m(a), m(b), m(c));
                    self.if_pos(a, b, c)
                }
                Node::Table(t, a) => {
                    let a = m(a);
                    self.table_lookup(t, a)
                }
            };
            map.insert(e, new);
        }
        roots.iter().map(|r| map[r]).collect()
    }

    /// Replace one variable by an expression everywhere in `e`.
    pub fn replace(&mut self, e: E, v: Var, by: E) -> E {
        self.subst(&[e], &mut |_, w| (w == v).then_some(by))[0]
    }

    /// Evaluate expressions directly (slow path, for tests and compile-time decisions).
    /// `val` gives each variable's value.
    pub fn eval_many(&self, roots: &[E], val: &dyn Fn(Var) -> f64) -> Vec<f64> {
        let order = self.reachable(roots);
        let mut v: FxHashMap<E, f64> = fx_map(order.len());
        for e in order {
            let g = |x: E| v[&x];
            let r = match self.node(e) {
                Node::Const(b) => f64::from_bits(b),
                Node::Var(w) => val(w),
                Node::Add(a, b) => g(a) + g(b),
                Node::Mul(a, b) => g(a) * g(b),
                Node::Div(a, b) => g(a) / g(b),
                Node::Pow(a, b) => g(a).powf(g(b)),
                Node::F1(f, a) => eval_f1(f, g(a)),
                Node::F2(f, a, b) => eval_f2(f, g(a), g(b)),
                Node::Clamp(x, lo, hi) => clamp(g(x), g(lo), g(hi)),
                Node::IfPos(c, a, b) => {
                    if g(c) > 0.0 {
                        g(a)
                    } else {
                        g(b)
                    }
                }
                Node::Table(t, a) => self.tables[t as usize].eval(g(a)),
            };
            v.insert(e, r);
        }
        roots.iter().map(|r| v[r]).collect()
    }

    /// Evaluate one expression directly.
    pub fn eval(&self, e: E, val: &dyn Fn(Var) -> f64) -> f64 {
        self.eval_many(&[e], val)[0]
    }

    /// The switching functions of the non-smooth primitives reachable from `roots`: each
    /// expression's sign change marks a discontinuity of the value or of its slope
    /// (max/min/clamp/abs/sign/step/if). Table kinks are not included (they are continuous).
    pub fn switching_functions(&mut self, roots: &[E]) -> Vec<E> {
        let mut out = Vec::new();
        for e in self.reachable(roots) {
            match self.node(e) {
                Node::F1(Func1::Abs | Func1::Sign | Func1::Step, a) => out.push(a),
                Node::F2(Func2::Max | Func2::Min, a, b) => {
                    let s = self.sub(a, b);
                    out.push(s)
                }
                Node::Clamp(x, lo, hi) => {
                    let s1 = self.sub(x, lo);
                    let s2 = self.sub(x, hi);
                    out.push(s1);
                    out.push(s2);
                }
                Node::IfPos(c, _, _) => out.push(c),
                _ => {}
            }
        }
        out.retain(|&s| self.as_const(s).is_none());
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// Up to three children of a node.
#[derive(Clone, Copy, Debug)]
pub struct Children {
    items: [E; 3],
    len: usize,
}

impl Children {
    /// The children as a slice.
    pub fn as_slice(&self) -> &[E] {
        &self.items[..self.len]
    }
}

/// clamp that tolerates lo > hi (returns lo) and never panics.
pub fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// Numeric value of a one-argument function.
pub fn eval_f1(f: Func1, x: f64) -> f64 {
    match f {
        Func1::Neg => -x,
        Func1::Sin => x.sin(),
        Func1::Cos => x.cos(),
        Func1::Tan => x.tan(),
        Func1::Exp => x.exp(),
        Func1::Ln => x.ln(),
        Func1::Sqrt => x.sqrt(),
        Func1::Abs => x.abs(),
        Func1::Sign => {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
        Func1::Tanh => x.tanh(),
        Func1::Atan => x.atan(),
        Func1::Asin => x.asin(),
        Func1::Acos => x.acos(),
        Func1::Sinh => x.sinh(),
        Func1::Cosh => x.cosh(),
        Func1::Step => {
            if x >= 0.0 {
                1.0
            } else {
                0.0
            }
        }
    }
}

/// Numeric value of a two-argument function.
pub fn eval_f2(f: Func2, a: f64, b: f64) -> f64 {
    match f {
        Func2::Max => a.max(b),
        Func2::Min => a.min(b),
        Func2::Atan2 => a.atan2(b),
        Func2::Sroot => {
            if a == 0.0 {
                0.0
            } else {
                a / (a * a + b * b).sqrt().sqrt()
            }
        }
    }
}

#[cfg(test)]
mod tests;
