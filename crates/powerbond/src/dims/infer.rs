//! Dimension inference of one expression string (the grammar of [`crate::expr::parse`]).
//!
//! Why a lexer and parser of its own rather than a walk over the IR that
//! [`crate::expr::parse`] builds: that parser has no syntax tree, it writes straight
//! into the hash-consed [`Pool`](crate::expr::Pool), which converts `70[bar]` to the
//! number 7e6 (the unit is gone), folds constants (`2 * 3[mm]`), shares equal
//! sub-expressions between laws and keeps no byte offsets, so neither the units the
//! check compares nor the `file:line:col` of the offending operator survive into the IR.
//! Checking needs both. The grammar is the same (every law of every example model goes
//! through both parsers in `tests/dims_check.rs`, `every_example`); the way to one parser is a syntax tree with spans and unit
//! annotations that `expr::parse` lowers into the IR and this module walks.
//! [`crate::compile::output_units`] infers the unit of an output *from the IR* (after
//! components are expanded and signals resolved), with the same dimension rules, and
//! reports `Unknown` where a bare-number parameter gives no dimension.

use super::Dim;
use crate::units;

/// A dimension error at a byte offset of the expression string.
#[derive(Clone, Debug, PartialEq)]
pub struct DimError {
    /// Byte offset in the expression string.
    pub offset: usize,
    /// What is inconsistent (names the two dimensions).
    pub message: String,
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64, Option<Dim>),
    Ident(String),
    LParen,
    RParen,
    Comma,
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    Cmp,
    Eof,
}

fn lex(src: &str) -> Option<Vec<(Tok, usize)>> {
    let b = src.as_bytes();
    let mut i = 0;
    let mut out = Vec::new();
    while i < b.len() {
        let c = b[i] as char;
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        let single = match c {
            '(' => Some(Tok::LParen),
            ')' => Some(Tok::RParen),
            ',' => Some(Tok::Comma),
            '+' => Some(Tok::Plus),
            '-' => Some(Tok::Minus),
            '*' => Some(Tok::Star),
            '/' => Some(Tok::Slash),
            '^' => Some(Tok::Caret),
            _ => None,
        };
        if let Some(t) = single {
            out.push((t, start));
            i += 1;
            continue;
        }
        if c == '<' || c == '>' {
            i += if b.get(i + 1) == Some(&b'=') { 2 } else { 1 };
            out.push((Tok::Cmp, start));
            continue;
        }
        if c.is_ascii_digit() || c == '.' {
            while i < b.len() && ((b[i] as char).is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let mut j = i + 1;
                if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
                    j += 1;
                }
                if j < b.len() && (b[j] as char).is_ascii_digit() {
                    i = j;
                    while i < b.len() && (b[i] as char).is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let v: f64 = src[start..i].parse().ok()?;
            // An optional unit in brackets.
            let mut j = i;
            while j < b.len() && (b[j] as char).is_whitespace() {
                j += 1;
            }
            let mut unit = None;
            if j < b.len() && b[j] == b'[' {
                let close = src[j..].find(']')? + j;
                let (_, d) = units::parse_unit(src[j + 1..close].trim()).ok()?;
                unit = Some(Dim::from(d));
                i = close + 1;
            }
            out.push((Tok::Num(v, unit), start));
            continue;
        }
        if c.is_ascii_alphabetic() || c == '_' {
            while i < b.len()
                && ((b[i] as char).is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'.')
            {
                i += 1;
            }
            out.push((Tok::Ident(src[start..i].to_string()), start));
            continue;
        }
        return None;
    }
    out.push((Tok::Eof, src.len()));
    Some(out)
}

/// The inferred dimension of a sub-expression, with its constant value when it is a
/// number known at parse time (for exponents).
#[derive(Clone, Copy, Debug)]
struct V {
    dim: Dim,
    konst: Option<f64>,
    /// The literal 0 (takes any dimension in sums, comparisons, min/max).
    zero: bool,
}

impl V {
    fn of(dim: Dim) -> V {
        V {
            dim,
            konst: None,
            zero: false,
        }
    }
}

struct P<'a> {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    env: &'a dyn Fn(&str) -> Option<Dim>,
    /// Whether a name of free dimension was used.
    saw_free: bool,
}

type R<T> = Result<T, DimError>;

const SYNTAX: &str = "unexpected token";
const NO_CMP: &str = "expected a comparison";

fn err(offset: usize, message: String) -> DimError {
    DimError { offset, message }
}

/// Unify two dimensions that must agree (`what` says where); the literal 0 and free
/// dimensions adopt the other.
fn agree(a: V, b: V, off: usize, what: &str) -> R<V> {
    if a.zero {
        return Ok(V::of(b.dim));
    }
    if b.zero {
        return Ok(V::of(a.dim));
    }
    match (a.dim, b.dim) {
        (Dim::Free, d) | (d, Dim::Free) => Ok(V::of(d)),
        (x, y) if x == y => Ok(V::of(x)),
        (x, y) => Err(err(
            off,
            format!("{what}: {} and {} do not agree", x.describe(), y.describe()),
        )),
    }
}

fn dimensionless(a: V, off: usize, what: &str) -> R<()> {
    match a.dim {
        Dim::Free => Ok(()),
        d if d.is_none() => Ok(()),
        d => Err(err(
            off,
            format!(
                "{what} needs a dimensionless argument, got {}",
                d.describe()
            ),
        )),
    }
}

impl P<'_> {
    fn peek(&self) -> &(Tok, usize) {
        &self.toks[self.pos.min(self.toks.len() - 1)]
    }
    fn bump(&mut self) -> (Tok, usize) {
        let t = self.peek().clone();
        self.pos += 1;
        t
    }
    fn expect(&mut self, t: Tok) -> R<()> {
        let (got, off) = self.bump();
        if got == t {
            Ok(())
        } else {
            Err(err(off, SYNTAX.into()))
        }
    }

    fn expr(&mut self) -> R<V> {
        let mut a = self.term()?;
        loop {
            let (t, off) = self.peek().clone();
            let sign = match t {
                Tok::Plus => 1.0,
                Tok::Minus => -1.0,
                _ => return Ok(a),
            };
            self.bump();
            let b = self.term()?;
            let what = if sign > 0.0 { "sum" } else { "difference" };
            let konst = match (a.konst, b.konst) {
                (Some(x), Some(y)) => Some(x + sign * y),
                _ => None,
            };
            let zero = a.zero && b.zero;
            let mut r = agree(a, b, off, what)?;
            r.konst = konst;
            r.zero = zero;
            a = r;
        }
    }

    fn term(&mut self) -> R<V> {
        let mut a = self.unary()?;
        loop {
            let (t, _) = self.peek().clone();
            let div = match t {
                Tok::Star => false,
                Tok::Slash => true,
                _ => return Ok(a),
            };
            self.bump();
            let b = self.unary()?;
            let dim = if div {
                a.dim.div(b.dim)
            } else {
                a.dim.mul(b.dim)
            };
            let konst = match (a.konst, b.konst) {
                (Some(x), Some(y)) => Some(if div { x / y } else { x * y }),
                _ => None,
            };
            // 0 * x is still a literal zero of any dimension.
            let zero = a.zero && !div;
            a = V { dim, konst, zero };
        }
    }

    fn unary(&mut self) -> R<V> {
        let (t, _) = self.peek().clone();
        match t {
            Tok::Minus => {
                self.bump();
                let mut v = self.unary()?;
                v.konst = v.konst.map(|x| -x);
                Ok(v)
            }
            Tok::Plus => {
                self.bump();
                self.unary()
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> R<V> {
        let base = self.primary()?;
        let (t, off) = self.peek().clone();
        if t != Tok::Caret {
            return Ok(base);
        }
        self.bump();
        let ex = self.unary()?;
        pow(base, ex, off, "^")
    }

    fn primary(&mut self) -> R<V> {
        let (t, off) = self.bump();
        match t {
            Tok::Num(v, unit) => Ok(V {
                dim: unit.unwrap_or(Dim::NONE),
                konst: if unit.is_none() { Some(v) } else { None },
                zero: v == 0.0,
            }),
            Tok::LParen => {
                let start = self.pos;
                let v = self.expr()?;
                self.expect(Tok::RParen)?;
                // `(0.1)`, a plain number in parentheses, is how a component passes on a
                // plain-number input: SI of the input's unit, so free.
                if self.pos == start + 2
                    && matches!(self.toks[start].0, Tok::Num(_, None))
                    && !v.zero
                {
                    return Ok(V {
                        dim: Dim::Free,
                        konst: v.konst,
                        zero: false,
                    });
                }
                Ok(v)
            }
            Tok::Ident(name) => {
                if self.peek().0 == Tok::LParen {
                    self.bump();
                    return self.call(&name, off);
                }
                if let Some(d) = (self.env)(&name) {
                    self.saw_free |= d == Dim::Free;
                    return Ok(V::of(d));
                }
                match name.as_str() {
                    "pi" => Ok(V {
                        dim: Dim::NONE,
                        konst: Some(std::f64::consts::PI),
                        zero: false,
                    }),
                    "t" | "time" => Ok(V::of(Dim::from(units::Dimension::TIME))),
                    _ => {
                        self.saw_free = true;
                        Ok(V::of(Dim::Free))
                    }
                }
            }
            _ => Err(err(off, SYNTAX.into())),
        }
    }

    fn cond(&mut self) -> R<()> {
        let a = self.expr()?;
        let (t, off) = self.bump();
        if t != Tok::Cmp {
            return Err(err(off, NO_CMP.into()));
        }
        let b = self.expr()?;
        agree(a, b, off, "comparison").map(|_| ())
    }

    fn call(&mut self, name: &str, off: usize) -> R<V> {
        let mut args: Vec<(V, usize)> = Vec::new();
        if name == "if" {
            self.cond()?;
            self.expect(Tok::Comma)?;
        }
        if self.peek().0 != Tok::RParen {
            loop {
                let at = self.peek().1;
                args.push((self.expr()?, at));
                match self.bump().0 {
                    Tok::Comma => continue,
                    Tok::RParen => break,
                    _ => return Err(err(off, SYNTAX.into())),
                }
            }
        } else {
            self.bump();
        }
        let none = V::of(Dim::NONE);
        let arg = |k: usize| args.get(k).copied().unwrap_or((V::of(Dim::Free), off));
        let what = format!("{name}()");
        match name {
            "sin" | "cos" | "tan" | "exp" | "ln" | "log" | "log10" | "tanh" | "atan" | "asin"
            | "acos" | "sinh" | "cosh" => {
                let (a, at) = arg(0);
                dimensionless(a, at, &what)?;
                Ok(none)
            }
            "sqrt" => {
                let (a, at) = arg(0);
                a.dim
                    .root(2)
                    .map(V::of)
                    .ok_or_else(|| err(at, format!("sqrt() of {}: {}", a.dim.describe(), ROOT)))
            }
            "abs" => Ok(V::of(arg(0).0.dim)),
            "sign" | "step" => Ok(none),
            "max" | "min" => {
                let mut acc = arg(0).0;
                for &(a, at) in args.iter().skip(1) {
                    acc = agree(acc, a, at, &format!("arguments of {what}"))?;
                }
                Ok(V::of(acc.dim))
            }
            "clamp" => {
                let (x, _) = arg(0);
                let (lo, at1) = arg(1);
                let (hi, at2) = arg(2);
                let r = agree(x, lo, at1, "clamp() bound")?;
                let r = agree(r, hi, at2, "clamp() bound")?;
                Ok(V::of(r.dim))
            }
            "atan2" => {
                let (a, _) = arg(0);
                let (b, at) = arg(1);
                agree(a, b, at, "arguments of atan2()")?;
                Ok(none)
            }
            "sroot" => {
                let (x, _) = arg(0);
                let (d, at) = arg(1);
                let r = agree(x, d, at, "arguments of sroot(x, d)")?;
                r.dim
                    .root(2)
                    .map(V::of)
                    .ok_or_else(|| err(at, format!("sroot() of {}: {}", r.dim.describe(), ROOT)))
            }
            "pow" => {
                let (a, _) = arg(0);
                let (b, at) = arg(1);
                pow(a, b, at, "pow()")
            }
            "if" => {
                let (a, _) = arg(0);
                let (b, at) = arg(1);
                let r = agree(a, b, at, "branches of if()")?;
                Ok(V::of(r.dim))
            }
            "cast" => Ok(V::of(arg(1).0.dim)),
            _ => Ok(V::of(Dim::Free)),
        }
    }
}

const ROOT: &str = "the result would have a fractional exponent finer than 1/12";

fn pow(base: V, ex: V, off: usize, what: &str) -> R<V> {
    dimensionless(ex, off, &format!("the exponent of {what}"))?;
    match base.dim {
        Dim::Free => Ok(V::of(Dim::Free)),
        d if d.is_none() => Ok(V {
            dim: Dim::NONE,
            konst: match (base.konst, ex.konst) {
                (Some(a), Some(b)) => Some(a.powf(b)),
                _ => None,
            },
            zero: false,
        }),
        d => {
            let Some(k) = ex.konst else {
                return Err(err(
                    off,
                    format!(
                        "{what}: {} raised to a power that is not a constant number",
                        d.describe()
                    ),
                ));
            };
            d.powf(k).map(V::of).ok_or_else(|| {
                err(
                    off,
                    format!(
                        "{what}: {} to the power {k}: {}",
                        d.describe(),
                        "the exponent must be a multiple of 1/12"
                    ),
                )
            })
        }
    }
}

/// Infer the dimension of `src`; `env` gives the dimension of a name (None: not a
/// name of the model: `t`, `time`, `pi`). A string that does not parse (it was
/// accepted by the model reader, so it is a quantity such as "70 bar") gives `Ok(None)`.
pub fn infer(src: &str, env: &dyn Fn(&str) -> Option<Dim>) -> Result<Option<Inferred>, DimError> {
    let Some(toks) = lex(src) else {
        return Ok(None);
    };
    let mut p = P {
        toks,
        pos: 0,
        env,
        saw_free: false,
    };
    let v = match p.expr() {
        Ok(v) => v,
        Err(e) if e.message == SYNTAX || e.message == NO_CMP => return Ok(None),
        Err(e) => return Err(e),
    };
    if p.peek().0 != Tok::Eof {
        return Ok(None);
    }
    Ok(Some(Inferred {
        dim: v.dim,
        free: p.saw_free,
        number: v.konst.is_some() && v.dim.is_none(),
        zero: v.zero,
    }))
}

/// What [`infer`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inferred {
    /// The dimension.
    pub dim: Dim,
    /// Whether it depends on a name of free dimension (a plain-number parameter).
    pub free: bool,
    /// Whether the expression is arithmetic of plain numbers only (`"1/3"`, `"(2)"`).
    pub number: bool,
    /// Whether it is the literal 0 (possibly times something).
    pub zero: bool,
}

/// True when `src` is only a number, optionally signed, without a unit (a value in SI
/// units of whatever the field expects).
pub fn is_plain_number(src: &str) -> bool {
    let mut s = src.trim();
    while let Some(inner) = s.strip_prefix('(').and_then(|x| x.strip_suffix(')')) {
        s = inner.trim();
    }
    let s = s.strip_prefix(['-', '+']).unwrap_or(s).trim_start();
    !s.is_empty()
        && s.parse::<f64>().is_ok()
        && s.chars().all(|c| c.is_ascii_digit() || ".eE+-".contains(c))
}
