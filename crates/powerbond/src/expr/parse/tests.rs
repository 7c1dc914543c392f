use super::*;
use crate::expr::Var;
use std::collections::HashMap;

/// A pool plus a resolver that makes every name except `foo`/`bar`/`sin` a parameter.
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

    fn parse(&mut self, s: &str) -> Result<E, ParseError> {
        let names = &mut self.names;
        parse(&mut self.pool, s, &mut |pool, name| {
            if matches!(name, "foo" | "bar" | "sin" | "pi") {
                return None;
            }
            let n = names.len() as u32;
            let v = *names.entry(name.to_string()).or_insert(Var::Param(n));
            pool.set_name(v, name);
            Some(pool.var(v))
        })
    }

    /// Parse and evaluate with the given variable values.
    fn eval(&mut self, s: &str, vals: &[(&str, f64)]) -> f64 {
        let e = self.parse(s).unwrap_or_else(|err| panic!("{s}: {err:?}"));
        let map: HashMap<Var, f64> = vals
            .iter()
            .filter_map(|(n, v)| self.names.get(*n).map(|&var| (var, *v)))
            .collect();
        self.pool
            .eval(e, &|v| map.get(&v).copied().unwrap_or(f64::NAN))
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

#[test]
fn evaluates_precedence_and_associativity() {
    let mut c = Ctx::new();
    let x = [("x", 3.0), ("y", 2.0), ("z", 5.0)];
    let cases: &[(&str, f64)] = &[
        ("1 + 2 * 3", 7.0),
        ("(1 + 2) * 3", 9.0),
        ("10 - 4 - 3", 3.0),
        ("2 * 3 / 4 * 5", 7.5),
        ("2^3^2", 512.0),
        ("(2^3)^2", 64.0),
        ("-x^2", -9.0),
        ("(-x)^2", 9.0),
        ("-2^2", -4.0),
        ("2^-1", 0.5),
        ("-x * y", -6.0),
        ("x - -y", 5.0),
        ("+x", 3.0),
        ("--x", 3.0),
        ("x^2 - 3*x + 1", 1.0),
        ("x / y / z", 0.3),
        ("-1e5", -1e5),
        ("1.5e-3 * 2", 3e-3),
        (".5 + 2.", 2.5),
        ("2*pi*x", 6.0 * std::f64::consts::PI),
        ("70[bar]", 7e6),
        ("2[mm]", 0.002),
        ("2 [mm] * x", 0.006),
        ("-70[bar]", -7e6),
    ];
    for &(s, want) in cases {
        let got = c.eval(s, &x);
        assert!(close(got, want), "{s}: {got} != {want}");
    }
}

#[test]
fn evaluates_functions() {
    let mut c = Ctx::new();
    let v = [
        ("x", 0.3),
        ("y", -2.0),
        ("d", 1e4),
        ("A.e", 2.0),
        ("B.f", 4.0),
    ];
    let cases: &[(&str, f64)] = &[
        ("sin(x) + cos(x)", 0.3f64.sin() + 0.3f64.cos()),
        ("tan(x)", 0.3f64.tan()),
        (
            "exp(x) * ln(2) - log(3)",
            0.3f64.exp() * 2f64.ln() - 3f64.ln(),
        ),
        ("log10(1000)", 3.0),
        ("log10(x)", 0.3f64.log10()),
        ("sqrt(4) + abs(y) + sign(y)", 3.0),
        ("tanh(x) + atan(x) + asin(x) + acos(x)", {
            let x = 0.3f64;
            x.tanh() + x.atan() + x.asin() + x.acos()
        }),
        ("sinh(x) - cosh(x)", 0.3f64.sinh() - 0.3f64.cosh()),
        ("step(x) + 10 * step(y) + 100 * step(0 * x)", 101.0),
        ("max(x, y)", 0.3),
        ("min(x, y)", -2.0),
        ("max(1, y, x, 0.2)", 1.0),
        ("min(x, 7, y, 3)", -2.0),
        ("atan2(y, x)", (-2.0f64).atan2(0.3)),
        ("sroot(y, d)", -2.0 / (4.0f64 + 1e8).sqrt().sqrt()),
        ("clamp(y, -1, 1) + clamp(x, 0, 0.1)", -0.9),
        ("pow(x, 2)", 0.09),
        ("A.e * B.f", 8.0),
    ];
    for &(s, want) in cases {
        let got = c.eval(s, &v);
        assert!(close(got, want), "{s}: {got} != {want}");
    }
}

#[test]
fn if_with_each_comparison() {
    let mut c = Ctx::new();
    for (xv, gt, ge, lt, le) in [
        (1.0, 0.0, 0.0, 1.0, 1.0),
        (2.0, 0.0, 1.0, 0.0, 1.0),
        (3.0, 1.0, 1.0, 0.0, 0.0),
    ] {
        let v = [("x", xv)];
        assert_eq!(c.eval("if(x > 2, 1, 0)", &v), gt, "x={xv} >");
        assert_eq!(c.eval("if(x >= 2, 1, 0)", &v), ge, "x={xv} >=");
        assert_eq!(c.eval("if(x < 2, 1, 0)", &v), lt, "x={xv} <");
        assert_eq!(c.eval("if(x <= 2, 1, 0)", &v), le, "x={xv} <=");
    }
    let v = [("x", 0.12), ("stroke", 0.1), ("k_stop", 1e6)];
    let got = c.eval("if(x > stroke, k_stop * (x - stroke), 0)", &v);
    assert!(close(got, 2e4), "{got}");
    // Arithmetic binds tighter than the comparison.
    assert_eq!(c.eval("if(x + 1 > 2 * x, 5, 6)", &[("x", 0.5)]), 5.0);
}

#[test]
fn model_file_examples_parse() {
    let mut c = Ctx::new();
    for s in [
        "q / C",
        "K_VPL * max(y, 0) * sroot(P_S - p_A, dp_lam)",
        "beta * s / (s + p_knee)",
        "C1.q / spool.x_v",
        "_x1 + a_b.c_d",
    ] {
        assert!(c.parse(s).is_ok(), "{s}");
    }
}

#[test]
fn resolve_is_asked_first_for_pi() {
    let mut pool = Pool::new();
    let mine = pool.var(Var::Param(7));
    let e = parse(&mut pool, "pi", &mut |_, n| (n == "pi").then_some(mine));
    assert_eq!(e, Ok(mine));
    let e = parse(&mut pool, "pi", &mut |_, _| None);
    assert_eq!(e.map(|e| pool.as_const(e)), Ok(Some(std::f64::consts::PI)));
}

#[test]
fn errors_with_offsets() {
    let cases: &[(&str, usize, &str)] = &[
        ("", 0, "empty expression"),
        ("   ", 0, "empty expression"),
        ("x + foo", 4, "unknown name 'foo'"),
        ("sinn(x)", 0, "unknown function 'sinn'"),
        ("x + 1)", 5, "unexpected ')'"),
        ("(x + 1", 0, "unclosed '('"),
        ("max(x, (y)", 3, "unclosed '('"),
        ("x +", 3, "missing operand at the end of the expression"),
        ("x * / y", 4, "missing operand before '/'"),
        ("()", 1, "missing operand before ')'"),
        ("max(x,)", 6, "missing operand before ')'"),
        ("max(x)", 0, "function 'max' takes at least 2 arguments"),
        ("1 + min()", 4, "function 'min' takes at least 2 arguments"),
        ("sin(x, y)", 0, "function 'sin' takes 1 argument"),
        ("atan2(x)", 0, "function 'atan2' takes 2 arguments"),
        ("clamp(x, 1)", 0, "function 'clamp' takes 3 arguments"),
        ("if(x > 1, 2)", 0, "function 'if' takes 3 arguments"),
        ("if()", 0, "function 'if' takes 3 arguments"),
        (
            "if(x, 1, 2)",
            4,
            "the condition of if must be a comparison: a > b, a >= b, a < b or a <= b",
        ),
        (
            "x > 2",
            2,
            "comparison '>' is only allowed as the condition of if(...)",
        ),
        (
            "if(x > 1, y <= 2, 3)",
            12,
            "comparison '<=' is only allowed as the condition of if(...)",
        ),
        (
            "max(x >= 1, 2)",
            6,
            "comparison '>=' is only allowed as the condition of if(...)",
        ),
        ("x y", 2, "unexpected 'y' (missing operator?)"),
        ("2x", 1, "unexpected 'x' (missing operator?)"),
        ("1e999", 0, "number '1e999' is out of range"),
        ("x + 2 $", 6, "unexpected character '$'"),
        ("x = 2", 2, "unexpected character '='"),
        ("é + 1", 0, "unexpected character 'é'"),
        ("x + µ", 4, "unexpected character 'µ'"),
        ("1 / 0", 2, "division by zero"),
        ("x / (2 - 2)", 2, "division by zero"),
        ("1e308 * 10", 6, "constant expression is not finite"),
        ("2 + ln(0)", 4, "constant expression is not finite"),
        ("sqrt(-1)", 0, "constant expression is not finite"),
        ("-1e200^2", 6, "constant expression is not finite"),
        ("2[bar", 1, "unclosed '[' of a unit"),
        ("2[]", 1, "empty unit '[]'"),
        (
            "x[bar]",
            1,
            "a unit in brackets must follow a number, e.g. 70[bar]",
        ),
        (
            "sin + 1",
            0,
            "function 'sin' needs its arguments in parentheses",
        ),
        ("x.", 1, "unexpected character '.'"),
    ];
    let mut c = Ctx::new();
    for &(s, off, msg) in cases {
        match c.parse(s) {
            Ok(e) => panic!("{s}: parsed as {e:?}"),
            Err(err) => {
                assert_eq!((err.offset, err.message.as_str()), (off, msg), "{s}");
                assert!(err.offset + err.len <= s.len(), "{s}: span out of range");
            }
        }
    }
}

#[test]
fn nesting_is_limited() {
    let mut c = Ctx::new();
    let ok = format!("{}x{}", "(".repeat(50), ")".repeat(50));
    assert!(c.parse(&ok).is_ok());
    for deep in [
        format!("{}x{}", "(".repeat(200), ")".repeat(200)),
        "(".repeat(100_000),
        "sin(".repeat(10_000),
        "x^".repeat(10_000) + "x",
    ] {
        let err = c.parse(&deep).err().map(|e| e.message);
        assert_eq!(err.as_deref(), Some("expression nested too deeply"));
    }
    // Long flat chains and many signs need no recursion.
    let long = vec!["x"; 20_000].join(" + ");
    assert!(c.parse(&long).is_ok());
    let signs = "-".repeat(10_001) + "x";
    let v = c.eval(&signs, &[("x", 2.0)]);
    assert_eq!(v, -2.0);
}

#[test]
fn parse_number_helper() {
    assert_eq!(parse_number("-1e5"), Some(-1e5));
    assert_eq!(parse_number(" 70[bar] "), Some(7e6));
    assert_eq!(parse_number("2[mm]"), Some(0.002));
    assert_eq!(parse_number("0.5"), Some(0.5));
    assert_eq!(parse_number("1e999"), None);
    assert_eq!(parse_number("x"), None);
    assert_eq!(parse_number("1 + 2"), None);
    assert_eq!(parse_number(""), None);
    assert_eq!(parse_number("-"), None);
}

/// Tiny deterministic PRNG (xorshift64*).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

#[test]
fn random_input_never_panics() {
    const PIECES: &[&str] = &[
        "x", "y", "A.e", "foo", "1", "2.5", "1e3", "1e", ".", "e", "+", "-", "*", "/", "^", "(",
        ")", ",", " ", "max", "min", "if", "sin", "log10", "clamp", "sroot", "pi", ">", ">=", "<",
        "<=", "=", "[", "]", "bar", "[bar]", "_", "µ", "é", "π", "😀", "\u{0}", "\t", "1e308", "9",
        "0",
    ];
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut c = Ctx::new();
    let mut n_ok = 0;
    for _ in 0..20_000 {
        let len = 1 + rng.below(12);
        let s: String = (0..len).map(|_| PIECES[rng.below(PIECES.len())]).collect();
        match c.parse(&s) {
            Ok(_) => n_ok += 1,
            Err(e) => {
                assert!(e.offset <= s.len() && e.offset + e.len <= s.len(), "{s:?}");
                assert!(s.is_char_boundary(e.offset), "{s:?}");
                assert!(!e.message.is_empty());
            }
        }
    }
    assert!(n_ok > 100, "too few valid samples: {n_ok}");
}
