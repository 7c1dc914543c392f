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
        "x", "y", "a", "0", "1", "2", "0.5", "3e7", "-", "-", "+", "*", "/", "^", "(", "(", ")",
        ")", "max(", "min(", "sin(", "sroot(", "clamp(", "if(", "abs(", ",", ">", ">=", "<", "<=",
        "pi", "log10(", " ", "1e-9", "x - y", "(-2)", "2 *", "é",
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
