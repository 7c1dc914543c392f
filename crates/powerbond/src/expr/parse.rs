//! Parser of expression strings (constitutive laws, modulations) into the IR.
//!
//! Grammar, from the loosest to the tightest binding:
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+')* power              -- so -x^2 = -(x^2)
//! power   := primary ('^' unary)?            -- right-associative: 2^3^2 = 2^9
//! primary := number ('[' unit ']')?          -- 70[bar] = 7e6 (SI)
//!          | name                            -- C1.q, spool.x_v, pi
//!          | function '(' args ')'
//!          | '(' expr ')'
//! cond    := expr ('>' | '>=' | '<' | '<=') expr   -- only as the first argument of if
//! ```
//!
//! Numbers use the `f64` syntax with an optional exponent (`1e-3`, `.5`, `2.`) and must be
//! finite. Names are letters, digits and `_`, with `.` between parts, not starting with a
//! digit; they are looked up with the caller's `resolve`. `pi` is π unless `resolve`
//! knows the name. Functions: `sin cos tan exp ln log (= ln) log10 sqrt abs sign tanh atan
//! asin acos sinh cosh step` (Heaviside), `max(a, b, ...)` and `min(a, b, ...)` (folded
//! from the left), `atan2(y, x)`, `sroot(x, d)`, `clamp(x, lo, hi)`, `pow(a, b)` and
//! `if(cond, a, b)`.
//!
//! `if(a > b, x, y)` becomes `if_pos(a - b, x, y)`; `a >= b` is exactly "not b > a", so it
//! becomes `if_pos(b - a, y, x)` (and `<`, `<=` likewise), which keeps the behaviour at
//! equality exact.
//!
//! Nesting (parentheses, calls, exponents) is limited to [`MAX_DEPTH`] levels, so hostile
//! input gives an error, never a stack overflow.

use super::{Func1, Func2, Pool, E};

/// Maximum nesting depth of parentheses, function calls and exponents.
pub const MAX_DEPTH: usize = 100;

/// A syntax or name error at a byte offset of the source string.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ParseError {
    /// Byte offset in the source string (0-based).
    pub offset: usize,
    /// Length in bytes of the offending piece of source (0 at the end of the input).
    pub len: usize,
    /// What is wrong.
    pub message: String,
}

impl ParseError {
    fn new(offset: usize, len: usize, message: impl Into<String>) -> Self {
        Self {
            offset,
            len,
            message: message.into(),
        }
    }
}

/// Parse `src` into `pool`; `resolve` maps identifiers to expressions (None: unknown name).
pub fn parse(
    pool: &mut Pool,
    src: &str,
    resolve: &mut dyn FnMut(&mut Pool, &str) -> Option<E>,
) -> Result<E, ParseError> {
    let toks = lex(src);
    let mut p = Parser {
        src,
        toks,
        pos: 0,
        depth: 0,
        resolve,
    };
    if p.peek()?.tok == Tok::Eof {
        return Err(ParseError::new(0, src.len(), "empty expression"));
    }
    let e = p.expr(pool)?;
    let t = p.peek()?;
    if t.tok != Tok::Eof {
        return Err(p.unexpected(t));
    }
    Ok(e)
}

/// Parse a lone number, optionally signed and with a unit in brackets (`"-1e5"`,
/// `"70[bar]"`, converted to SI). None when `src` is anything else or not finite.
pub fn parse_number(src: &str) -> Option<f64> {
    let toks = lex(src);
    let mut i = 0;
    let mut sign = 1.0;
    while let Some(t) = toks.get(i) {
        match t.tok {
            Tok::Minus => sign = -sign,
            Tok::Plus => {}
            _ => break,
        }
        i += 1;
    }
    match (toks.get(i).map(|t| &t.tok), toks.get(i + 1).map(|t| &t.tok)) {
        (Some(Tok::Num(v)), Some(Tok::Eof)) => Some(sign * v),
        _ => None,
    }
}

/// SI factor of a unit written in brackets after a number.
fn unit_factor(s: &str) -> Result<f64, String> {
    crate::units::parse_unit(s)
        .map(|(f, _)| f)
        .map_err(|e| e.to_string())
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Cmp {
    Gt,
    Ge,
    Lt,
    Le,
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Ident,
    LParen,
    RParen,
    Comma,
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    Cmp(Cmp),
    Eof,
    /// A lexical error; the lexer stops after it.
    Error(String),
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    off: usize,
    len: usize,
}

fn is_ident_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}

fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Tokenise the whole source; ends with `Eof` or with one `Error` token.
fn lex(src: &str) -> Vec<Token> {
    let b = src.as_bytes();
    let at = |i: usize| -> char { src[i..].chars().next().unwrap_or('\0') };
    let mut toks = Vec::new();
    let mut i = 0;
    let push_err = |toks: &mut Vec<Token>, off: usize, len: usize, msg: String| {
        toks.push(Token {
            tok: Tok::Error(msg),
            off,
            len,
        });
    };
    while i < b.len() {
        let c = at(i);
        if c.is_whitespace() {
            i += c.len_utf8();
            continue;
        }
        let start = i;
        let single = |t: Tok| Token {
            tok: t,
            off: start,
            len: 1,
        };
        match c {
            '(' => toks.push(single(Tok::LParen)),
            ')' => toks.push(single(Tok::RParen)),
            ',' => toks.push(single(Tok::Comma)),
            '+' => toks.push(single(Tok::Plus)),
            '-' => toks.push(single(Tok::Minus)),
            '*' => toks.push(single(Tok::Star)),
            '/' => toks.push(single(Tok::Slash)),
            '^' => toks.push(single(Tok::Caret)),
            '>' | '<' => {
                let eq = b.get(i + 1) == Some(&b'=');
                let cmp = match (c, eq) {
                    ('>', false) => Cmp::Gt,
                    ('>', true) => Cmp::Ge,
                    ('<', false) => Cmp::Lt,
                    _ => Cmp::Le,
                };
                let len = if eq { 2 } else { 1 };
                toks.push(Token {
                    tok: Tok::Cmp(cmp),
                    off: start,
                    len,
                });
                i += len;
                continue;
            }
            _ if c.is_ascii_digit()
                || (c == '.' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) =>
            {
                match lex_number(src, i) {
                    Ok((v, end)) => {
                        toks.push(Token {
                            tok: Tok::Num(v),
                            off: start,
                            len: end - start,
                        });
                        i = end;
                        continue;
                    }
                    Err(e) => {
                        push_err(&mut toks, e.offset, e.len, e.message);
                        return toks;
                    }
                }
            }
            _ if is_ident_start(c) => {
                let mut j = i + 1;
                loop {
                    match b.get(j) {
                        Some(&d) if is_ident_char(d as char) => j += 1,
                        Some(b'.') if b.get(j + 1).is_some_and(|&d| is_ident_start(d as char)) => {
                            j += 1
                        }
                        _ => break,
                    }
                }
                toks.push(Token {
                    tok: Tok::Ident,
                    off: start,
                    len: j - start,
                });
                i = j;
                continue;
            }
            _ => {
                let msg = if c == '[' {
                    "a unit in brackets must follow a number, e.g. 70[bar]".to_string()
                } else {
                    format!("unexpected character '{c}'")
                };
                push_err(&mut toks, start, c.len_utf8(), msg);
                return toks;
            }
        }
        i += 1;
    }
    toks.push(Token {
        tok: Tok::Eof,
        off: src.len(),
        len: 0,
    });
    toks
}

/// A number literal starting at byte `i`, with an optional `[unit]`; returns the SI value
/// and the end offset.
fn lex_number(src: &str, i: usize) -> Result<(f64, usize), ParseError> {
    let b = src.as_bytes();
    let digits = |mut j: usize| {
        while b.get(j).is_some_and(u8::is_ascii_digit) {
            j += 1;
        }
        j
    };
    let mut j = digits(i);
    if b.get(j) == Some(&b'.') {
        j = digits(j + 1);
    }
    if matches!(b.get(j), Some(b'e' | b'E')) {
        let k = if matches!(b.get(j + 1), Some(b'+' | b'-')) {
            j + 2
        } else {
            j + 1
        };
        if b.get(k).is_some_and(u8::is_ascii_digit) {
            j = digits(k);
        }
    }
    let text = &src[i..j];
    let mut v: f64 = text
        .parse()
        .map_err(|_| ParseError::new(i, j - i, format!("invalid number '{text}'")))?;
    if !v.is_finite() {
        return Err(ParseError::new(
            i,
            j - i,
            format!("number '{text}' is out of range"),
        ));
    }
    // Optional unit in brackets, possibly after blanks.
    let rest = &src[j..];
    let skip = rest.len() - rest.trim_start().len();
    let mut end = j;
    if rest[skip..].starts_with('[') {
        let open = j + skip;
        let Some(close_rel) = src[open..].find(']') else {
            return Err(ParseError::new(open, 1, "unclosed '[' of a unit"));
        };
        let close = open + close_rel;
        let unit = &src[open + 1..close];
        let uoff = open + 1 + (unit.len() - unit.trim_start().len());
        let unit = unit.trim();
        if unit.is_empty() {
            return Err(ParseError::new(open, close + 1 - open, "empty unit '[]'"));
        }
        let f = unit_factor(unit).map_err(|m| ParseError::new(uoff, unit.len(), m))?;
        v *= f;
        if !v.is_finite() {
            return Err(ParseError::new(
                i,
                close + 1 - i,
                "value with its unit is out of range",
            ));
        }
        end = close + 1;
    }
    Ok((v, end))
}

/// What a function name stands for.
#[derive(Clone, Copy)]
enum Fun {
    F1(Func1),
    Log10,
    /// max/min of two or more arguments.
    Fold(Func2),
    F2(Func2),
    Pow,
    Clamp,
    If,
    /// `cast(x, 1[unit])`: the value of `x`; the second argument only declares the
    /// dimension for the dimension check ([`crate::dims`]).
    Cast,
}

fn function(name: &str) -> Option<Fun> {
    use Func1::*;
    Some(match name {
        "sin" => Fun::F1(Sin),
        "cos" => Fun::F1(Cos),
        "tan" => Fun::F1(Tan),
        "exp" => Fun::F1(Exp),
        "ln" | "log" => Fun::F1(Ln),
        "log10" => Fun::Log10,
        "sqrt" => Fun::F1(Sqrt),
        "abs" => Fun::F1(Abs),
        "sign" => Fun::F1(Sign),
        "tanh" => Fun::F1(Tanh),
        "atan" => Fun::F1(Atan),
        "asin" => Fun::F1(Asin),
        "acos" => Fun::F1(Acos),
        "sinh" => Fun::F1(Sinh),
        "cosh" => Fun::F1(Cosh),
        "step" => Fun::F1(Step),
        "max" => Fun::Fold(Func2::Max),
        "min" => Fun::Fold(Func2::Min),
        "atan2" => Fun::F2(Func2::Atan2),
        "sroot" => Fun::F2(Func2::Sroot),
        "pow" => Fun::Pow,
        "clamp" => Fun::Clamp,
        "if" => Fun::If,
        "cast" => Fun::Cast,
        _ => return None,
    })
}

/// `e`, unless it folded to a non-finite constant (an error at token `t`).
fn finite(pool: &Pool, e: E, t: &Token) -> Result<E, ParseError> {
    match pool.as_const(e) {
        Some(v) if !v.is_finite() => Err(ParseError::new(
            t.off,
            t.len,
            "constant expression is not finite",
        )),
        _ => Ok(e),
    }
}

struct Parser<'s, 'r> {
    src: &'s str,
    toks: Vec<Token>,
    pos: usize,
    depth: usize,
    resolve: &'r mut dyn FnMut(&mut Pool, &str) -> Option<E>,
}

impl Parser<'_, '_> {
    /// The current token (a lexical error surfaces here, when the parser reaches it).
    fn peek(&self) -> Result<Token, ParseError> {
        let t = self.toks.get(self.pos).cloned().unwrap_or(Token {
            tok: Tok::Eof,
            off: self.src.len(),
            len: 0,
        });
        match t.tok {
            Tok::Error(m) => Err(ParseError::new(t.off, t.len, m)),
            _ => Ok(t),
        }
    }

    fn bump(&mut self) {
        if self.pos < self.toks.len() {
            self.pos += 1;
        }
    }

    fn text(&self, t: &Token) -> &str {
        self.src.get(t.off..t.off + t.len).unwrap_or("")
    }

    fn enter(&mut self, at: &Token) -> Result<(), ParseError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(ParseError::new(
                at.off,
                at.len,
                "expression nested too deeply",
            ));
        }
        Ok(())
    }

    fn leave(&mut self) {
        self.depth = self.depth.saturating_sub(1);
    }

    /// Error for a token that cannot continue the expression here.
    fn unexpected(&self, t: Token) -> ParseError {
        let s = self.text(&t);
        let msg = match t.tok {
            Tok::Eof => "unexpected end of expression".to_string(),
            Tok::Cmp(_) => {
                format!("comparison '{s}' is only allowed as the condition of if(...)")
            }
            Tok::Num(_) | Tok::Ident => format!("unexpected '{s}' (missing operator?)"),
            _ => format!("unexpected '{s}'"),
        };
        ParseError::new(t.off, t.len, msg)
    }

    fn expr(&mut self, pool: &mut Pool) -> Result<E, ParseError> {
        let mut acc = self.term(pool)?;
        loop {
            let t = self.peek()?;
            match t.tok {
                Tok::Plus => {
                    self.bump();
                    let r = self.term(pool)?;
                    acc = {
                        let e = pool.add(acc, r);
                        finite(pool, e, &t)?
                    };
                }
                Tok::Minus => {
                    self.bump();
                    let r = self.term(pool)?;
                    acc = {
                        let e = pool.sub(acc, r);
                        finite(pool, e, &t)?
                    };
                }
                _ => return Ok(acc),
            }
        }
    }

    fn term(&mut self, pool: &mut Pool) -> Result<E, ParseError> {
        let mut acc = self.unary(pool)?;
        loop {
            let t = self.peek()?;
            match t.tok {
                Tok::Star => {
                    self.bump();
                    let r = self.unary(pool)?;
                    acc = {
                        let e = pool.mul(acc, r);
                        finite(pool, e, &t)?
                    };
                }
                Tok::Slash => {
                    self.bump();
                    let r = self.unary(pool)?;
                    if pool.is_const(r, 0.0) {
                        return Err(ParseError::new(t.off, t.len, "division by zero"));
                    }
                    acc = {
                        let e = pool.div(acc, r);
                        finite(pool, e, &t)?
                    };
                }
                _ => return Ok(acc),
            }
        }
    }

    fn unary(&mut self, pool: &mut Pool) -> Result<E, ParseError> {
        let mut negate = false;
        loop {
            match self.peek()?.tok {
                Tok::Minus => negate = !negate,
                Tok::Plus => {}
                _ => break,
            }
            self.bump();
        }
        let p = self.power(pool)?;
        Ok(if negate { pool.neg(p) } else { p })
    }

    fn power(&mut self, pool: &mut Pool) -> Result<E, ParseError> {
        let base = self.primary(pool)?;
        let t = self.peek()?;
        if t.tok != Tok::Caret {
            return Ok(base);
        }
        self.bump();
        self.enter(&t)?;
        let ex = self.unary(pool)?;
        self.leave();
        let e = pool.pow(base, ex);
        finite(pool, e, &t)
    }

    fn primary(&mut self, pool: &mut Pool) -> Result<E, ParseError> {
        let t = self.peek()?;
        match t.tok {
            Tok::Num(v) => {
                self.bump();
                Ok(pool.c(v))
            }
            Tok::Ident => {
                self.bump();
                if self.peek()?.tok == Tok::LParen {
                    return self.call(pool, t);
                }
                let name = self.text(&t).to_string();
                if let Some(e) = (self.resolve)(pool, &name) {
                    return Ok(e);
                }
                if name == "pi" {
                    return Ok(pool.c(std::f64::consts::PI));
                }
                let msg = if function(&name).is_some() {
                    format!("function '{name}' needs its arguments in parentheses")
                } else {
                    format!("unknown name '{name}'")
                };
                Err(ParseError::new(t.off, t.len, msg))
            }
            Tok::LParen => {
                self.bump();
                self.enter(&t)?;
                let e = self.expr(pool)?;
                self.close(&t)?;
                self.leave();
                Ok(e)
            }
            Tok::Eof => Err(ParseError::new(
                t.off,
                0,
                "missing operand at the end of the expression",
            )),
            _ => {
                let s = self.text(&t);
                let msg = match t.tok {
                    Tok::Cmp(_) => {
                        format!("comparison '{s}' is only allowed as the condition of if(...)")
                    }
                    _ => format!("missing operand before '{s}'"),
                };
                Err(ParseError::new(t.off, t.len, msg))
            }
        }
    }

    /// Expect the `)` that closes the `(` token `open`.
    fn close(&mut self, open: &Token) -> Result<(), ParseError> {
        let t = self.peek()?;
        match t.tok {
            Tok::RParen => {
                self.bump();
                Ok(())
            }
            Tok::Eof => Err(ParseError::new(open.off, open.len, "unclosed '('")),
            _ => Err(self.unexpected(t)),
        }
    }

    /// `a > b` and friends, as (switching expression, swap branches).
    fn condition(&mut self, pool: &mut Pool) -> Result<(E, bool), ParseError> {
        let a = self.expr(pool)?;
        let t = self.peek()?;
        let Tok::Cmp(c) = t.tok else {
            return Err(ParseError::new(
                t.off,
                t.len,
                "the condition of if must be a comparison: a > b, a >= b, a < b or a <= b",
            ));
        };
        self.bump();
        let b = self.expr(pool)?;
        Ok(match c {
            Cmp::Gt => (pool.sub(a, b), false),
            Cmp::Lt => (pool.sub(b, a), false),
            // a >= b  <=>  not (b > a)
            Cmp::Ge => (pool.sub(b, a), true),
            Cmp::Le => (pool.sub(a, b), true),
        })
    }

    /// A call `name(...)`; the name has been consumed and the current token is `(`.
    fn call(&mut self, pool: &mut Pool, name_tok: Token) -> Result<E, ParseError> {
        let name = self.text(&name_tok).to_string();
        let Some(fun) = function(&name) else {
            return Err(ParseError::new(
                name_tok.off,
                name_tok.len,
                format!("unknown function '{name}'"),
            ));
        };
        let open = self.peek()?;
        self.bump();
        self.enter(&open)?;
        let mut args: Vec<E> = Vec::new();
        let mut cond: Option<(E, bool)> = None;
        if self.peek()?.tok == Tok::RParen {
            self.bump();
        } else {
            loop {
                if matches!(fun, Fun::If) && cond.is_none() && args.is_empty() {
                    cond = Some(self.condition(pool)?);
                } else {
                    args.push(self.expr(pool)?);
                }
                let t = self.peek()?;
                match t.tok {
                    Tok::Comma => self.bump(),
                    Tok::RParen => {
                        self.bump();
                        break;
                    }
                    Tok::Eof => {
                        return Err(ParseError::new(open.off, open.len, "unclosed '('"));
                    }
                    _ => return Err(self.unexpected(t)),
                }
            }
        }
        self.leave();
        let r = apply(pool, fun, cond, &args, &name, &name_tok)?;
        finite(pool, r, &name_tok)
    }
}

/// Build the node of a call from its parsed arguments (checking the arity).
fn apply(
    pool: &mut Pool,
    fun: Fun,
    cond: Option<(E, bool)>,
    args: &[E],
    name: &str,
    name_tok: &Token,
) -> Result<E, ParseError> {
    let arity_err = |what: &str| {
        ParseError::new(
            name_tok.off,
            name_tok.len,
            format!("function '{name}' takes {what}"),
        )
    };
    Ok(match fun {
        Fun::F1(f) => match args[..] {
            [a] => pool.f1(f, a),
            _ => return Err(arity_err("1 argument")),
        },
        Fun::Log10 => match args[..] {
            [a] => {
                let l = pool.f1(Func1::Ln, a);
                let l10 = pool.c(std::f64::consts::LN_10);
                pool.div(l, l10)
            }
            _ => return Err(arity_err("1 argument")),
        },
        Fun::Fold(f) => match args[..] {
            [first, ref rest @ ..] if !rest.is_empty() => {
                rest.iter().fold(first, |acc, &x| pool.f2(f, acc, x))
            }
            _ => return Err(arity_err("at least 2 arguments")),
        },
        Fun::F2(f) => match args[..] {
            [a, b] => pool.f2(f, a, b),
            _ => return Err(arity_err("2 arguments")),
        },
        Fun::Pow => match args[..] {
            [a, b] => pool.pow(a, b),
            _ => return Err(arity_err("2 arguments")),
        },
        Fun::Clamp => match args[..] {
            [x, lo, hi] => pool.clamp(x, lo, hi),
            _ => return Err(arity_err("3 arguments")),
        },
        Fun::Cast => match args[..] {
            [a, _] => a,
            _ => return Err(arity_err("2 arguments (a value and a unit such as 1[N])")),
        },
        Fun::If => match (cond, args) {
            (Some((c, swap)), &[a, b]) => {
                if swap {
                    pool.if_pos(c, b, a)
                } else {
                    pool.if_pos(c, a, b)
                }
            }
            _ => return Err(arity_err("3 arguments")),
        },
    })
}

#[cfg(test)]
mod tests;
