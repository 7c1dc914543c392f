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
mod tests;
