//! Printing expressions as readable text and as LaTeX.
//!
//! # Text
//!
//! [`to_text`] writes the syntax that [`parse`](super::parse::parse) reads, with as few
//! parentheses as the precedences allow, and so that parsing the text again (with the
//! same names) gives back the very same node: sums print flat (`a + b - c + d`),
//! `a + (-b)` prints `a - b`, products and quotients flat (`a * b / c`), powers are
//! right-associative (`x^y^z`), `max(max(a, b), c)` prints `max(a, b, c)`, an `if` node
//! prints its switching expression as a comparison (`if(x > stroke, a, b)`), constants
//! in their shortest round-trip form, plain or with an exponent, whichever is shorter
//! (`0.5`, `100`, `12345`, `1e3`, `2.1e7`, `1e-12`). Exceptions to the round trip: table lookups print as
//! `table_3(x)` and non-finite constants as `inf`, `-inf`, `NaN`, which the parser does
//! not read.
//!
//! # Size guard
//!
//! Printing walks the DAG as a tree, with an explicit stack (no recursion). If the fully
//! expanded text would exceed [`SHARE_LIMIT`] characters, every shared sub-expression
//! (used more than once and itself longer than a few characters) is printed once, as a
//! numbered definition after the expression, and referred to as `$k`:
//!
//! ```text
//! $2 * $2 + x
//! where
//!   $1 = x * x + x
//!   $2 = $1 * $1 + x
//! ```
//!
//! Definitions are numbered in dependency order. Output longer than [`MAX_OUTPUT`]
//! bytes is cut and ends with `...`.
//!
//! # LaTeX
//!
//! [`to_latex`] writes math-mode LaTeX: `\frac{a}{b}`, `a \cdot b`, `x^{2}`, `\sqrt{x}`,
//! `\sin\left(x\right)`, `\max(a, b)`, `\begin{cases}` for `if`, numbers plain for
//! 1e-3 <= |v| < 1e6 and otherwise as `2.1 \cdot 10^{7}` or `10^{-12}`, names with
//! their first underscore as a subscript (`p_A` -> `p_{A}`, `K_VPL` -> `K_{VPL}`,
//! `x1` -> `x_{1}`), Greek names as letters
//! (`omega_V` -> `\omega_{V}`), other characters escaped.

use super::{Func1, Func2, Node, Pool, E};
use std::collections::HashMap;

/// Expanded size (in characters, estimated) above which shared sub-expressions are
/// printed once as `$k` definitions.
pub const SHARE_LIMIT: usize = 20_000;

/// Output longer than this many bytes is truncated with `...`.
pub const MAX_OUTPUT: usize = 1_000_000;

/// Shared sub-expressions estimated shorter than this are repeated, not named.
const MIN_SHARED: usize = 24;

/// Readable infix text.
pub fn to_text(pool: &Pool, e: E) -> String {
    Printer::render(pool, e, Style::Text)
}

/// LaTeX math.
pub fn to_latex(pool: &Pool, e: E) -> String {
    Printer::render(pool, e, Style::Latex)
}

/// An equation as text: `"{lhs} = {rhs}"`, e.g. `equation_text("dx/dt", pool, e)`.
pub fn equation_text(lhs: &str, pool: &Pool, e: E) -> String {
    format!("{lhs} = {}", to_text(pool, e))
}

// Precedence levels: a node of level l needs parentheses where level r > l is required.
const SUM: u8 = 0;
const PROD: u8 = 1;
const UNARY: u8 = 2;
const POW: u8 = 3;
const ATOM: u8 = 4;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Style {
    Text,
    Latex,
}

enum Task {
    Lit(&'static str),
    Own(String),
    /// Print node `e` where level `req` is required; `lead` is true at the start of a
    /// sum term, argument or parenthesis (where a leading minus sign reads correctly).
    Expr {
        e: E,
        req: u8,
        lead: bool,
    },
}

fn ex(e: E, req: u8, lead: bool) -> Task {
    Task::Expr { e, req, lead }
}

struct Printer<'p> {
    pool: &'p Pool,
    style: Style,
    /// Shared nodes printed as `$k`.
    refs: HashMap<E, usize>,
    /// The node being defined (printed in full even when it is in `refs`).
    root: E,
    out: String,
    truncated: bool,
}

impl<'p> Printer<'p> {
    fn render(pool: &'p Pool, e: E, style: Style) -> String {
        let mut p = Printer {
            pool,
            style,
            refs: HashMap::new(),
            root: e,
            out: String::new(),
            truncated: false,
        };
        p.refs = shared_refs(pool, e);
        p.emit(e);
        if !p.refs.is_empty() {
            let mut defs: Vec<(usize, E)> = p.refs.iter().map(|(&e, &k)| (k, e)).collect();
            defs.sort_unstable();
            p.out.push_str(match style {
                Style::Text => "\nwhere",
                Style::Latex => ",\\quad\\text{where}",
            });
            for (i, (k, d)) in defs.into_iter().enumerate() {
                if p.truncated {
                    break;
                }
                let sep = match (style, i) {
                    (Style::Text, _) => "\n  ",
                    (Style::Latex, 0) => "\\quad ",
                    (Style::Latex, _) => ",\\quad ",
                };
                p.out.push_str(sep);
                p.out.push_str(&p.ref_name(k));
                p.out.push_str(" = ");
                p.emit(d);
            }
        }
        if p.truncated {
            p.out.push_str(" ...");
        }
        p.out
    }

    fn ref_name(&self, k: usize) -> String {
        match self.style {
            Style::Text => format!("${k}"),
            Style::Latex => format!("\\${k}"),
        }
    }

    /// Print `r` in full (its shared children as references) at the end of `out`.
    fn emit(&mut self, r: E) {
        self.root = r;
        let mut stack = vec![ex(r, SUM, true)];
        while let Some(t) = stack.pop() {
            if self.out.len() > MAX_OUTPUT {
                self.truncated = true;
                return;
            }
            match t {
                Task::Lit(s) => self.out.push_str(s),
                Task::Own(s) => self.out.push_str(&s),
                Task::Expr { e, req, lead } => {
                    let seq = self.expand(e, req, lead);
                    stack.extend(seq.into_iter().rev());
                }
            }
        }
    }

    fn is_ref(&self, e: E) -> bool {
        e != self.root && self.refs.contains_key(&e)
    }

    /// The node behind `e`, or None when `e` prints as a `$k` reference.
    fn node(&self, e: E) -> Option<Node> {
        (!self.is_ref(e)).then(|| self.pool.node(e))
    }

    fn neg_const(&self, e: E) -> Option<f64> {
        match self.node(e) {
            Some(Node::Const(b)) if f64::from_bits(b) < 0.0 => Some(f64::from_bits(b)),
            _ => None,
        }
    }

    /// A term printed with a minus sign in a sum: `-u` or a negative constant.
    fn is_negative(&self, e: E) -> bool {
        matches!(self.node(e), Some(Node::F1(Func1::Neg, _))) || self.neg_const(e).is_some()
    }

    fn level(&self, e: E) -> u8 {
        let latex = self.style == Style::Latex;
        match self.node(e) {
            None => ATOM,
            Some(Node::Const(b)) => {
                let v = f64::from_bits(b);
                if v < 0.0 {
                    UNARY
                } else if latex && latex_num(v).contains("10^{") {
                    if latex_num(v).starts_with("10^{") {
                        POW
                    } else {
                        PROD
                    }
                } else {
                    ATOM
                }
            }
            Some(Node::Add(..)) => SUM,
            Some(Node::Mul(..)) => PROD,
            Some(Node::Div(..)) => {
                if latex {
                    POW
                } else {
                    PROD
                }
            }
            Some(Node::Pow(..)) => POW,
            Some(Node::F1(Func1::Neg, _)) => UNARY,
            Some(_) => ATOM,
        }
    }

    fn is_prod(&self, e: E) -> bool {
        match self.node(e) {
            Some(Node::Mul(..)) => true,
            Some(Node::Div(..)) => self.style == Style::Text,
            _ => false,
        }
    }

    /// The two factors of a product that ends a chain, in print order: constants, then
    /// names, then other atoms and powers, then the rest (ties in node order).
    fn mul_pair(&self, a: E, b: E) -> (E, E) {
        let rank = |x: E| match self.node(x) {
            Some(Node::Const(_)) => 0,
            None | Some(Node::Var(_)) => 1,
            Some(_) if self.level(x) >= POW => 2,
            Some(_) => 3,
        };
        if rank(b) < rank(a) {
            (b, a)
        } else {
            (a, b)
        }
    }

    /// The factors and operators of a product/quotient chain, in print order.
    fn prod_chain(&self, e: E) -> Vec<(&'static str, E)> {
        let (mul, div) = match self.style {
            Style::Text => (" * ", " / "),
            Style::Latex => (" \\cdot ", " / "),
        };
        let mut rev = Vec::new();
        let mut cur = e;
        loop {
            match self.pool.node(cur) {
                Node::Mul(a, b) => {
                    if self.is_prod(a) {
                        rev.push((mul, b));
                        cur = a;
                    } else if self.is_prod(b) {
                        rev.push((mul, a));
                        cur = b;
                    } else {
                        let (x, y) = self.mul_pair(a, b);
                        rev.push((mul, y));
                        rev.push(("", x));
                        break;
                    }
                }
                Node::Div(a, b) => {
                    rev.push((div, b));
                    if self.is_prod(a) {
                        cur = a;
                    } else {
                        rev.push(("", a));
                        break;
                    }
                }
                _ => {
                    rev.push(("", cur));
                    break;
                }
            }
        }
        rev.reverse();
        rev
    }

    /// True when the text of `u` starts with a number (so `-u` would read as a negative
    /// constant times the rest, a different node).
    fn starts_with_const(&self, mut u: E) -> bool {
        loop {
            match self.node(u) {
                Some(Node::Const(_)) => return true,
                Some(Node::Mul(a, b)) => {
                    u = if self.is_prod(a) {
                        a
                    } else if self.is_prod(b) {
                        b
                    } else {
                        self.mul_pair(a, b).0
                    }
                }
                Some(Node::Div(a, _)) if self.style == Style::Text => u = a,
                _ => return false,
            }
        }
    }

    /// The pieces that print `e`.
    fn expand(&self, e: E, req: u8, lead: bool) -> Vec<Task> {
        let mut seq = Vec::new();
        if self.is_ref(e) {
            let k = self.refs.get(&e).copied().unwrap_or(0);
            seq.push(Task::Own(self.ref_name(k)));
            return seq;
        }
        let paren = self.level(e) < req || (!lead && self.neg_const(e).is_some());
        let (open, close) = match self.style {
            Style::Text => ("(", ")"),
            Style::Latex => ("\\left(", "\\right)"),
        };
        if paren {
            seq.push(Task::Lit(open));
        }
        match self.style {
            Style::Text => self.body_text(e, lead || paren, &mut seq),
            Style::Latex => self.body_latex(e, lead || paren, &mut seq),
        }
        if paren {
            seq.push(Task::Lit(close));
        }
        seq
    }

    /// A sum chain, flat: the nested sum is always printed first, so the text parses back
    /// (left to right) into the same nodes.
    fn sum(&self, e: E, lead: bool, seq: &mut Vec<Task>) {
        let mut rev = Vec::new();
        let mut cur = e;
        while let Node::Add(a, b) = self.pool.node(cur) {
            let is_add = |x: E| matches!(self.node(x), Some(Node::Add(..)));
            if is_add(a) {
                rev.push(b);
                cur = a;
            } else if is_add(b) {
                rev.push(a);
                cur = b;
            } else {
                let (x, y) = if self.is_negative(a) && !self.is_negative(b) {
                    (b, a)
                } else {
                    (a, b)
                };
                rev.push(y);
                rev.push(x);
                break;
            }
        }
        rev.reverse();
        let Some((&first, rest)) = rev.split_first() else {
            return;
        };
        seq.push(ex(first, PROD, lead));
        for &t in rest {
            if let Some(v) = self.neg_const(t) {
                seq.push(Task::Lit(" - "));
                seq.push(Task::Own(self.number(-v)));
            } else if let Some(Node::F1(Func1::Neg, u)) = self.node(t) {
                seq.push(Task::Lit(" - "));
                seq.push(ex(u, PROD, false));
            } else {
                seq.push(Task::Lit(" + "));
                seq.push(ex(t, PROD, false));
            }
        }
    }

    /// The two sides of the comparison that prints the switching expression `c` of an if:
    /// `p > q` for `c = p - q`, `u < 0` for `c = -u`, else `c > 0`.
    fn condition(&self, c: E, seq: &mut Vec<Task>) {
        let side = |x: E, seq: &mut Vec<Task>| {
            if let Some(v) = self.neg_const(x) {
                seq.push(Task::Own(self.number(-v)));
            } else if let Some(Node::F1(Func1::Neg, u)) = self.node(x) {
                seq.push(ex(u, SUM, false));
            }
        };
        match self.node(c) {
            Some(Node::Add(a, b)) if self.is_negative(a) || self.is_negative(b) => {
                let (p, q) = if self.is_negative(b) { (a, b) } else { (b, a) };
                seq.push(ex(p, SUM, true));
                seq.push(Task::Lit(" > "));
                side(q, seq);
            }
            Some(Node::F1(Func1::Neg, u)) => {
                seq.push(ex(u, SUM, true));
                seq.push(Task::Lit(" < 0"));
            }
            _ => {
                seq.push(ex(c, SUM, true));
                seq.push(Task::Lit(" > 0"));
            }
        }
    }

    /// Arguments separated by commas.
    fn args(&self, args: &[E], seq: &mut Vec<Task>) {
        for (i, &a) in args.iter().enumerate() {
            if i > 0 {
                seq.push(Task::Lit(", "));
            }
            seq.push(ex(a, SUM, true));
        }
    }

    /// The arguments of a chain `max(max(a, b), c)` as `[a, b, c]`.
    fn fold_args(&self, f: Func2, e: E) -> Vec<E> {
        let mut rev = Vec::new();
        let mut cur = e;
        loop {
            match self.pool.node(cur) {
                Node::F2(g, a, b) if g == f && (cur == e || !self.is_ref(cur)) => {
                    rev.push(b);
                    cur = a;
                }
                _ => {
                    rev.push(cur);
                    break;
                }
            }
        }
        rev.reverse();
        rev
    }

    fn number(&self, v: f64) -> String {
        match self.style {
            Style::Text => fmt_num(v),
            Style::Latex => latex_num(v),
        }
    }

    fn body_text(&self, e: E, lead: bool, seq: &mut Vec<Task>) {
        let call = |name: &'static str, args: &[E], seq: &mut Vec<Task>| {
            seq.push(Task::Lit(name));
            seq.push(Task::Lit("("));
            self.args(args, seq);
            seq.push(Task::Lit(")"));
        };
        match self.pool.node(e) {
            Node::Const(b) => seq.push(Task::Own(fmt_num(f64::from_bits(b)))),
            Node::Var(v) => seq.push(Task::Own(self.pool.var_name(v))),
            Node::Add(..) => self.sum(e, lead, seq),
            Node::Mul(..) | Node::Div(..) => {
                for (i, (op, x)) in self.prod_chain(e).into_iter().enumerate() {
                    if i == 0 {
                        seq.push(ex(x, PROD, lead));
                    } else {
                        seq.push(Task::Lit(op));
                        seq.push(ex(x, POW, false));
                    }
                }
            }
            Node::Pow(a, b) => {
                seq.push(ex(a, ATOM, false));
                seq.push(Task::Lit("^"));
                seq.push(ex(b, POW, false));
            }
            Node::F1(Func1::Neg, u) => {
                seq.push(Task::Lit("-"));
                let req = if self.starts_with_const(u) { POW } else { PROD };
                seq.push(ex(u, req, false));
            }
            Node::F1(f, a) => call(f1_name(f), &[a], seq),
            Node::F2(f @ (Func2::Max | Func2::Min), ..) => {
                call(f2_name(f), &self.fold_args(f, e), seq)
            }
            Node::F2(f, a, b) => call(f2_name(f), &[a, b], seq),
            Node::Clamp(x, lo, hi) => call("clamp", &[x, lo, hi], seq),
            Node::IfPos(c, a, b) => {
                seq.push(Task::Lit("if("));
                self.condition(c, seq);
                seq.push(Task::Lit(", "));
                self.args(&[a, b], seq);
                seq.push(Task::Lit(")"));
            }
            Node::Table(t, a) => {
                seq.push(Task::Own(format!("table_{t}(")));
                seq.push(ex(a, SUM, true));
                seq.push(Task::Lit(")"));
            }
        }
    }

    fn body_latex(&self, e: E, lead: bool, seq: &mut Vec<Task>) {
        // \cmd\left(args\right)
        let call = |cmd: &'static str, args: &[E], seq: &mut Vec<Task>| {
            seq.push(Task::Lit(cmd));
            seq.push(Task::Lit("\\left("));
            self.args(args, seq);
            seq.push(Task::Lit("\\right)"));
        };
        let wrap = |pre: &'static str, a: E, post: &'static str, seq: &mut Vec<Task>| {
            seq.push(Task::Lit(pre));
            seq.push(ex(a, SUM, true));
            seq.push(Task::Lit(post));
        };
        match self.pool.node(e) {
            Node::Const(b) => seq.push(Task::Own(latex_num(f64::from_bits(b)))),
            Node::Var(v) => seq.push(Task::Own(latex_name(&self.pool.var_name(v)))),
            Node::Add(..) => self.sum(e, lead, seq),
            Node::Mul(..) => {
                for (i, (op, x)) in self.prod_chain(e).into_iter().enumerate() {
                    if i == 0 {
                        seq.push(ex(x, PROD, lead));
                    } else {
                        seq.push(Task::Lit(op));
                        seq.push(ex(x, POW, false));
                    }
                }
            }
            Node::Div(a, b) => {
                wrap("\\frac{", a, "}", seq);
                wrap("{", b, "}", seq);
            }
            Node::Pow(a, b) => {
                seq.push(ex(a, ATOM, false));
                wrap("^{", b, "}", seq);
            }
            Node::F1(Func1::Neg, u) => {
                seq.push(Task::Lit("-"));
                seq.push(ex(u, PROD, false));
            }
            Node::F1(Func1::Sqrt, a) => wrap("\\sqrt{", a, "}", seq),
            Node::F1(Func1::Abs, a) => wrap("\\left|", a, "\\right|", seq),
            Node::F1(f, a) => call(f1_latex(f), &[a], seq),
            Node::F2(f @ (Func2::Max | Func2::Min), ..) => {
                seq.push(Task::Lit(if f == Func2::Max { "\\max(" } else { "\\min(" }));
                self.args(&self.fold_args(f, e), seq);
                seq.push(Task::Lit(")"));
            }
            Node::F2(f, a, b) => {
                let cmd = match f {
                    Func2::Atan2 => "\\operatorname{atan2}",
                    _ => "\\operatorname{sroot}",
                };
                call(cmd, &[a, b], seq)
            }
            Node::Clamp(x, lo, hi) => call("\\operatorname{clamp}", &[x, lo, hi], seq),
            Node::IfPos(c, a, b) => {
                wrap("\\begin{cases} ", a, " & \\text{if } ", seq);
                self.condition(c, seq);
                wrap(" \\\\ ", b, " & \\text{otherwise} \\end{cases}", seq);
            }
            Node::Table(t, a) => {
                seq.push(Task::Own(format!("\\operatorname{{table}}_{{{t}}}")));
                wrap("\\left(", a, "\\right)", seq);
            }
        }
    }
}

/// The shared nodes to print as `$k` (empty when the expanded text is small enough).
fn shared_refs(pool: &Pool, root: E) -> HashMap<E, usize> {
    let order = pool.reachable(&[root]);
    let pos: HashMap<E, usize> = order.iter().enumerate().map(|(i, &e)| (e, i)).collect();
    let mut size = vec![0usize; order.len()];
    let mut uses = vec![0usize; order.len()];
    for (i, &e) in order.iter().enumerate() {
        let own = match pool.node(e) {
            Node::Const(_) => 8,
            Node::Var(v) => pool.var_name(v).len(),
            Node::Add(..) | Node::Mul(..) | Node::Div(..) => 5,
            Node::Pow(..) => 3,
            Node::F1(..) => 6,
            Node::F2(..) => 9,
            Node::Clamp(..) => 11,
            Node::IfPos(..) => 14,
            Node::Table(..) => 12,
        };
        let mut s: usize = own;
        for c in pool.children(e).as_slice() {
            // Children have smaller ids, so they come earlier in `order`.
            if let Some(&j) = pos.get(c) {
                s = s.saturating_add(size[j]);
                uses[j] += 1;
            }
        }
        size[i] = s;
    }
    let mut refs = HashMap::new();
    if size.last().copied().unwrap_or(0) <= SHARE_LIMIT {
        return refs;
    }
    for (i, &e) in order.iter().enumerate() {
        let leaf = matches!(pool.node(e), Node::Const(_) | Node::Var(_));
        if e != root && !leaf && uses[i] >= 2 && size[i] >= MIN_SHARED {
            let k = refs.len() + 1;
            refs.insert(e, k);
        }
    }
    refs
}

/// Shortest round-trip text of a number: plain or with exponent, whichever is shorter
/// (plain on a tie).
fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.into();
    }
    let plain = format!("{v}");
    let exp = format!("{v:e}");
    if exp.len() < plain.len() {
        exp
    } else {
        plain
    }
}

/// A number in LaTeX: plain for 1e-3 <= |v| < 1e6 (`0.5`, `1000`), else with a power of
/// ten (`2.1 \cdot 10^{7}`, `10^{-12}`).
fn latex_num(v: f64) -> String {
    if v.is_nan() {
        return "\\mathrm{NaN}".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "\\infty" } else { "-\\infty" }.into();
    }
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        return format!("{v}");
    }
    let s = format!("{v:e}");
    match s.split_once('e') {
        None => s,
        Some((m, x)) => match m {
            "1" => format!("10^{{{x}}}"),
            "-1" => format!("-10^{{{x}}}"),
            _ => format!("{m} \\cdot 10^{{{x}}}"),
        },
    }
}

fn f1_name(f: Func1) -> &'static str {
    match f {
        Func1::Neg => "-",
        Func1::Sin => "sin",
        Func1::Cos => "cos",
        Func1::Tan => "tan",
        Func1::Exp => "exp",
        Func1::Ln => "ln",
        Func1::Sqrt => "sqrt",
        Func1::Abs => "abs",
        Func1::Sign => "sign",
        Func1::Tanh => "tanh",
        Func1::Atan => "atan",
        Func1::Asin => "asin",
        Func1::Acos => "acos",
        Func1::Sinh => "sinh",
        Func1::Cosh => "cosh",
        Func1::Step => "step",
    }
}

fn f1_latex(f: Func1) -> &'static str {
    match f {
        Func1::Neg => "-",
        Func1::Sin => "\\sin",
        Func1::Cos => "\\cos",
        Func1::Tan => "\\tan",
        Func1::Exp => "\\exp",
        Func1::Ln => "\\ln",
        Func1::Sqrt => "\\sqrt",
        Func1::Abs => "\\operatorname{abs}",
        Func1::Sign => "\\operatorname{sign}",
        Func1::Tanh => "\\tanh",
        Func1::Atan => "\\arctan",
        Func1::Asin => "\\arcsin",
        Func1::Acos => "\\arccos",
        Func1::Sinh => "\\sinh",
        Func1::Cosh => "\\cosh",
        Func1::Step => "\\operatorname{step}",
    }
}

fn f2_name(f: Func2) -> &'static str {
    match f {
        Func2::Max => "max",
        Func2::Min => "min",
        Func2::Atan2 => "atan2",
        Func2::Sroot => "sroot",
    }
}

const GREEK: &[&str] = &[
    "alpha", "beta", "gamma", "Gamma", "delta", "Delta", "epsilon", "zeta", "eta", "theta",
    "Theta", "kappa", "lambda", "Lambda", "mu", "nu", "xi", "Xi", "pi", "Pi", "rho", "sigma",
    "Sigma", "tau", "phi", "Phi", "chi", "psi", "Psi", "omega", "Omega",
];

/// One part of a name: a Greek letter as its command, other text escaped.
fn latex_part(s: &str) -> String {
    if GREEK.contains(&s) {
        return format!("\\{s}");
    }
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '\\' => out.push_str("\\backslash{}"),
            '{' | '}' | '#' | '$' | '%' | '&' | '_' => {
                out.push('\\');
                out.push(c)
            }
            '^' => out.push_str("\\hat{}"),
            '~' => out.push_str("\\sim{}"),
            _ => out.push(c),
        }
    }
    out
}

/// A variable name in LaTeX: `p_A` -> `p_{A}`, `omega_V` -> `\omega_{V}`, `x1` -> `x_{1}`.
fn latex_name(name: &str) -> String {
    if let Some((base, sub)) = name.split_once('_') {
        if !base.is_empty() && !sub.is_empty() {
            return format!("{}_{{{}}}", latex_part(base), latex_part(sub));
        }
    }
    let digits = name.len() - name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    let base = &name[..name.len() - digits];
    if digits > 0 && !base.is_empty() && base.chars().all(|c| c.is_ascii_alphabetic()) {
        return format!("{}_{{{}}}", latex_part(base), &name[base.len()..]);
    }
    latex_part(name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::parse::parse;
    use crate::expr::{LookupTable, Var};

    /// Parsing with a resolver that makes every name a parameter (kept across calls).
    struct Ctx {
        pool: Pool,
        names: HashMap<String, Var>,
    }

    impl Ctx {
        fn new() -> Self {
            Self {
                pool: Pool::new(),
                names: HashMap::new(),
            }
        }

        fn parse(&mut self, s: &str) -> Result<E, crate::expr::parse::ParseError> {
            let names = &mut self.names;
            parse(&mut self.pool, s, &mut |pool, name| {
                if name == "pi" {
                    return None;
                }
                let n = names.len() as u32;
                let v = *names.entry(name.to_string()).or_insert(Var::Param(n));
                pool.set_name(v, name);
                Some(pool.var(v))
            })
        }

        fn ok(&mut self, s: &str) -> E {
            self.parse(s).unwrap_or_else(|e| panic!("{s}: {e:?}"))
        }

        fn text(&mut self, s: &str) -> String {
            let e = self.ok(s);
            to_text(&self.pool, e)
        }

        fn latex(&mut self, s: &str) -> String {
            let e = self.ok(s);
            to_latex(&self.pool, e)
        }
    }

    /// parse -> print -> parse gives the same node.
    fn round_trip(c: &mut Ctx, s: &str) -> String {
        let e = c.ok(s);
        let t = to_text(&c.pool, e);
        let back = c
            .parse(&t)
            .unwrap_or_else(|err| panic!("{s} -> {t}: {err:?}"));
        assert_eq!(back, e, "{s} -> {t}");
        t
    }

    #[test]
    fn round_trips() {
        let mut c = Ctx::new();
        // Create some names and constants first so that node ids come in varied orders.
        for s in ["z", "3", "y", "2", "b + a", "x", "s"] {
            c.ok(s);
        }
        for s in [
            "q / C",
            "K_VPL * max(y, 0) * sroot(P_S - p_A, dp_lam)",
            "beta * s / (s + p_knee)",
            "if(x > stroke, k_stop * (x - stroke), 0)",
            "-1e5",
            "2*pi*f",
            "A.e * B.f",
            "x^2 - 3*x + 1",
            "-x^2",
            "2^3^2",
            "70[bar]",
            "x^y^z",
            "(x^y)^z",
            "(-2)^x",
            "x^-2",
            "x^(-y)",
            "-2 * x",
            "-(2 * x)",
            "-(2 / x)",
            "-(2 / x * y)",
            "-x * y",
            "-(x * y) * 2",
            "x * -2",
            "y + -2 * x",
            "y - 2 * x",
            "-(-2 * x)",
            "y - (-2 * x)",
            "a + b + c + d",
            "a - b + c - d",
            "z + (a + b)",
            "(a + b) + (c + d)",
            "z - (a + b)",
            "-a - b",
            "-3 - x",
            "x - 3",
            "3 + x",
            "-(a + b)",
            "a * b * c",
            "z * (a * b)",
            "(a * b) * (c * d)",
            "a / b / c",
            "a / (b / c)",
            "a / (b * c)",
            "a * b / c * d",
            "z * (a / b)",
            "x / -2",
            "-2 / x",
            "1 / x",
            "max(a, b, c, d)",
            "max(a, max(b, c))",
            "min(max(a, b), c)",
            "if(x >= 2, a, b)",
            "if(x < y, a, b)",
            "if(x <= 0, a, b)",
            "if(-x - y > 0, a, b)",
            "if(x > 3, a, b)",
            "if(x + y > a + b, 1, 2)",
            "if(sin(x) > 0, 1, 2)",
            "if(x * y > 0, a, -a)",
            "clamp(x, -1, 1)",
            "atan2(y, x) + sroot(x, 1e4)",
            "sin(x) * cos(x) / tan(x) + exp(-x) - ln(x) + log10(x)",
            "sqrt(abs(x)) + sign(x) * step(x - 1)",
            "tanh(x) + atan(x) + asin(x) + acos(x) + sinh(x) + cosh(x)",
            "2.1e7 * x + 1e-12 * y + 0.5 * z + 123456 * a + 0.000123 * b",
            "x + 0.1 + 0.2",
            "pow(x, 0.5) * pow(2, x)",
            "1e300 * x",
            "-x",
            "--x",
            "x - x",
            "a.b.c + C1.q",
        ] {
            round_trip(&mut c, s);
        }
    }

    #[test]
    fn text_is_readable() {
        let mut c = Ctx::new();
        let cases: &[(&str, &str)] = &[
            ("a + b - c + d", "a + b - c + d"),
            ("x^2 - 3*x + 1", "x^2 - 3 * x + 1"),
            ("-x^2", "-x^2"),
            ("2^3^2", "512"),
            ("x^y^z", "x^y^z"),
            ("(x^y)^z", "(x^y)^z"),
            ("(a*b)/(c*d)", "a * b / (c * d)"),
            ("-(2 * x)", "-(2 * x)"),
            ("-x * y", "-x * y"),
            ("q / C", "q / C"),
            ("70[bar]", "7e6"),
            ("21000000", "2.1e7"),
            ("0.5 + 1e-12 * x", "0.5 + 1e-12 * x"),
            ("-1e5", "-1e5"),
            ("max(a, b, c)", "max(a, b, c)"),
            (
                "if(x > stroke, k_stop * (x - stroke), 0)",
                "if(x > stroke, k_stop * (x - stroke), 0)",
            ),
            ("if(x >= 1, a, b)", "if(1 > x, b, a)"),
            ("if(x < 0, a, b)", "if(x < 0, a, b)"),
            ("if(x > 0, a, b)", "if(x > 0, a, b)"),
            ("clamp(x, 0, 1)", "clamp(x, 0, 1)"),
            ("sroot(dp, 1e4)", "sroot(dp, 1e4)"),
            ("x * (-2)", "-(2 * x)"),
            ("y + (-2) * x", "y - 2 * x"),
            ("x / (-2)", "x / (-2)"),
        ];
        for &(s, want) in cases {
            assert_eq!(c.text(s), want, "{s}");
        }
        let e = c.ok("x * a - y");
        assert_eq!(equation_text("dx/dt", &c.pool, e), "dx/dt = a * x - y");
        let t = c.pool.add_table(LookupTable {
            x: vec![0.0, 1.0],
            y: vec![0.0, 2.0],
        });
        let x = c.ok("x");
        let tl = c.pool.table_lookup(t, x);
        assert_eq!(to_text(&c.pool, tl), "table_0(x)");
        assert_eq!(
            to_latex(&c.pool, tl),
            "\\operatorname{table}_{0}\\left(x\\right)"
        );
    }

    #[test]
    fn latex_strings() {
        let mut c = Ctx::new();
        let cases: &[(&str, &str)] = &[
            ("q / C", "\\frac{q}{C}"),
            (
                "K_VPL * max(y, 0) * sroot(P_S - p_A, dp_lam)",
                "K_{VPL} \\cdot \\max(y, 0) \\cdot \\operatorname{sroot}\\left(P_{S} - p_{A}, dp_{lam}\\right)",
            ),
            ("beta * s / (s + p_knee)", "\\frac{\\beta \\cdot s}{s + p_{knee}}"),
            ("omega_V^2 * sin(x)", "\\omega_{V}^{2} \\cdot \\sin\\left(x\\right)"),
            ("sqrt(rho * zeta)", "\\sqrt{\\rho \\cdot \\zeta}"),
            ("(a + b)^2", "\\left(a + b\\right)^{2}"),
            ("(a / b)^2", "\\left(\\frac{a}{b}\\right)^{2}"),
            ("2.1e7 * x1", "2.1 \\cdot 10^{7} \\cdot x_{1}"),
            ("1e-12 * A.e", "10^{-12} \\cdot A.e"),
            ("1000 * x + 0.5", "1000 \\cdot x + 0.5"),
            ("(2e-9)^x", "\\left(2 \\cdot 10^{-9}\\right)^{x}"),
            ("-u * w", "-u \\cdot w"),
            ("abs(x - y)", "\\left|x - y\\right|"),
            (
                "if(x > stroke, k_stop * (x - stroke), 0)",
                "\\begin{cases} k_{stop} \\cdot \\left(x - stroke\\right) & \\text{if } x > stroke \\\\ 0 & \\text{otherwise} \\end{cases}",
            ),
        ];
        for &(s, want) in cases {
            assert_eq!(c.latex(s), want, "{s}");
        }
        assert_eq!(latex_name("Delta_p"), "\\Delta_{p}");
        assert_eq!(latex_name("a_b_c"), "a_{b\\_c}");
        assert_eq!(latex_name("x_"), "x\\_");
        assert_eq!(latex_name("50%"), "50\\%");
        assert_eq!(latex_name("pi"), "\\pi");
    }

    #[test]
    fn shared_dags_print_with_references() {
        let mut c = Ctx::new();
        let x = c.ok("x");
        let mut e = x;
        for _ in 0..60 {
            let sq = c.pool.mul(e, e);
            e = c.pool.add(sq, x);
        }
        let t = to_text(&c.pool, e);
        assert!(t.len() < 10_000, "{}", t.len());
        assert!(t.contains("\nwhere\n  $1 = "), "{t}");
        assert!(t.lines().next().is_some_and(|l| l.contains('$')), "{t}");
        let l = to_latex(&c.pool, e);
        assert!(l.contains("\\text{where}"));
        // Small shared sub-expressions are simply repeated.
        let small = c.ok("(x + y) * (x + y) + sin(x + y)");
        assert_eq!(to_text(&c.pool, small), "(x + y) * (x + y) + sin(x + y)");
    }

    #[test]
    fn deep_chains_print_without_recursion() {
        let mut c = Ctx::new();
        let x = c.ok("x");
        let mut e = x;
        let k = c.pool.c(1.5);
        for _ in 0..200_000 {
            e = c.pool.mul(e, k);
            e = c.pool.add(e, x);
            e = c.pool.f1(Func1::Sin, e);
        }
        let t = to_text(&c.pool, e);
        assert!(t.len() <= MAX_OUTPUT + 100 && t.ends_with(" ..."));
        let l = to_latex(&c.pool, e);
        assert!(l.len() <= MAX_OUTPUT + 100);
        // A moderately deep one prints completely.
        let mut e = x;
        for _ in 0..300 {
            e = c.pool.mul(e, k);
            e = c.pool.add(e, x);
        }
        let t = to_text(&c.pool, e);
        assert!(!t.ends_with("..."));
    }

    struct Rng(u64);

    impl Rng {
        fn below(&mut self, n: usize) -> usize {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) % n as u64) as usize
        }
    }

    /// Random well-formed-ish expressions: whatever parses must print and parse back to
    /// the same node.
    #[test]
    fn random_round_trips() {
        const PIECES: &[&str] = &[
            "x", "y", "a", "0", "1", "2", "0.5", "3e7", "-", "-", "+", "*", "/", "^", "(", "(",
            ")", ")", "max(", "min(", "sin(", "sroot(", "clamp(", "if(", "abs(", ",", ">", ">=",
            "<", "<=", "pi", "log10(", " ", "1e-9", "x - y", "(-2)", "2 *", "é",
        ];
        let mut rng = Rng(0x0123_4567_89AB_CDEF);
        let mut c = Ctx::new();
        let mut n_ok = 0;
        for _ in 0..30_000 {
            let len = 1 + rng.below(14);
            let s: String = (0..len).map(|_| PIECES[rng.below(PIECES.len())]).collect();
            let Ok(e) = c.parse(&s) else { continue };
            n_ok += 1;
            let t = to_text(&c.pool, e);
            let _ = to_latex(&c.pool, e);
            let back = c
                .parse(&t)
                .unwrap_or_else(|err| panic!("{s:?} -> {t:?}: {err:?}"));
            assert_eq!(back, e, "{s:?} -> {t:?}");
        }
        assert!(n_ok > 300, "too few valid samples: {n_ok}");
    }
}
