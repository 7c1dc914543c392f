//! The C back end against the native evaluation: for every example model the generated C,
//! compiled with the machine's C compiler under `-std=c99 -Wall -Wextra -pedantic -Werror`
//! and called through a small driver, gives the right-hand side, outputs, switching
//! functions, Jacobian (sparse, dense and directional) and initial state of `System` at
//! random points to 1e-12 relative (1e-9 with nonlinear loops, solved by Newton to a
//! relative step of 1e-12 in both); two exports are the same bytes; a parameter set in C
//! (`PREFIX_set_param`) changes the results as `System::set_param` does.

use powerbond::compile::{compile, CompileOptions, System};
use powerbond::export::c::{generate, CCode};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn example_models() -> Vec<PathBuf> {
    let mut v = Vec::new();
    for d in [
        "examples/verification",
        "examples/shaker/models",
        "examples/components",
    ] {
        let mut f: Vec<PathBuf> = std::fs::read_dir(root().join(d))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        f.sort();
        v.extend(f);
    }
    v
}

fn cc() -> String {
    std::env::var("CC").unwrap_or_else(|_| "cc".into())
}

/// A driver reading `k (index value)*` parameter settings, then `npts (t x[N] v[N])*`,
/// and printing x0, then per point rhs, outputs, roots, Jacobian values, dense Jacobian and
/// J v, each number as %.17g on its own line.
fn driver(pf: &str) -> String {
    format!(
        r#"#include <stdio.h>
#include "{pf}.h"
static void put(const double *v, int n) {{ int i; for (i = 0; i < n; i++) printf("%.17g\n", v[i]); }}
int main(void)
{{
  static {pf}_model m;
  double t, x[{pf}_N_STATES + 1], v[{pf}_N_STATES + 1], dx[{pf}_N_STATES + 1], y[{pf}_N_OUTPUTS + 1];
  double g[{pf}_N_ROOTS + 1], jac[{pf}_N_JAC + 1], J[{pf}_N_STATES * {pf}_N_STATES + 1], jv[{pf}_N_STATES + 1];
  int k, npts, i, p;
  {pf}_init(&m);
  if (scanf("%d", &k) != 1) return 1;
  while (k-- > 0) {{ double val; if (scanf("%d %lf", &p, &val) != 2) return 1; {pf}_set_param(&m, p, val); }}
  put(m.x0, {pf}_N_STATES);
  if (scanf("%d", &npts) != 1) return 1;
  while (npts-- > 0) {{
    if (scanf("%lf", &t) != 1) return 1;
    for (i = 0; i < {pf}_N_STATES; i++) if (scanf("%lf", &x[i]) != 1) return 1;
    for (i = 0; i < {pf}_N_STATES; i++) if (scanf("%lf", &v[i]) != 1) return 1;
    {pf}_rhs(&m, t, x, dx); put(dx, {pf}_N_STATES);
    {pf}_outputs(&m, t, x, y); put(y, {pf}_N_OUTPUTS);
    {pf}_roots(&m, t, x, g); put(g, {pf}_N_ROOTS);
    {pf}_jacobian(&m, t, x, jac); put(jac, {pf}_N_JAC);
    {pf}_jacobian_dense(&m, t, x, J); put(J, {pf}_N_STATES * {pf}_N_STATES);
    {pf}_directional(&m, t, x, v, jv); put(jv, {pf}_N_STATES);
  }}
  return 0;
}}
"#
    )
}

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn build_driver(dir: &Path, code: &CCode) -> PathBuf {
    let pf = &code.prefix;
    std::fs::write(dir.join(format!("{pf}.h")), &code.header).unwrap();
    std::fs::write(dir.join(format!("{pf}.c")), &code.source).unwrap();
    std::fs::write(dir.join("driver.c"), driver(pf)).unwrap();
    let exe = dir.join("driver");
    let out = Command::new(cc())
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "-O2",
            "-o",
        ])
        .arg(&exe)
        .arg(dir.join(format!("{pf}.c")))
        .arg(dir.join("driver.c"))
        .arg("-lm")
        .output()
        .expect("a C compiler (cc, or $CC) is needed for the C back end's tests");
    assert!(
        out.status.success(),
        "{pf}: the generated C does not compile cleanly:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    exe
}

/// The same quantities from the native system, in the driver's order.
fn native(sys: &System, pts: &[(f64, Vec<f64>, Vec<f64>)]) -> Vec<f64> {
    let n = sys.n_states();
    let pat = sys.jacobian_pattern().to_vec();
    let mut all = sys.x0().to_vec();
    for (t, x, v) in pts {
        let mut dx = vec![0.0; n];
        sys.rhs(*t, x, &mut dx);
        all.extend(&dx);
        let mut y = vec![0.0; sys.output_names().len()];
        sys.outputs(*t, x, &mut y);
        all.extend(&y);
        let mut g = vec![0.0; sys.n_roots()];
        sys.roots(*t, x, &mut g);
        all.extend(&g);
        let mut jac = vec![0.0; pat.len()];
        sys.jacobian(*t, x, &mut jac);
        all.extend(&jac);
        let mut dense = vec![0.0; n * n];
        let mut jv = vec![0.0; n];
        for (k, &(i, j)) in pat.iter().enumerate() {
            dense[i * n + j] = jac[k];
            jv[i] += jac[k] * v[j];
        }
        // (the driver's own calls evaluate the Jacobian twice more at the same point)
        sys.jacobian(*t, x, &mut jac);
        sys.jacobian(*t, x, &mut jac);
        all.extend(&dense);
        all.extend(&jv);
    }
    all
}

fn compare(name: &str, sys: &System, exe: &Path, sets: &[(usize, f64)], seed: u64) {
    let n = sys.n_states();
    let mut rng = Rng(seed);
    let x0 = sys.x0().to_vec();
    let nom = sys.nominals();
    let t_end = 1.0;
    let mut pts = Vec::new();
    for _ in 0..8 {
        let t = t_end * rng.next();
        let x: Vec<f64> = (0..n)
            .map(|i| x0[i] + nom[i] * (rng.next() - 0.5) * 0.2)
            .collect();
        let v: Vec<f64> = (0..n).map(|_| rng.next() - 0.5).collect();
        pts.push((t, x, v));
    }
    let mut input = format!("{}\n", sets.len());
    for (i, v) in sets {
        input += &format!("{i} {v:e}\n");
    }
    input += &format!("{}\n", pts.len());
    for (t, x, v) in &pts {
        input += &format!("{t:e}");
        for a in x.iter().chain(v) {
            input += &format!(" {a:e}");
        }
        input.push('\n');
    }
    let mut child = Command::new(exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{name}: driver failed");
    let got: Vec<f64> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| match l.trim() {
            "nan" | "-nan" => f64::NAN,
            "inf" => f64::INFINITY,
            "-inf" => f64::NEG_INFINITY,
            s => s.parse().unwrap(),
        })
        .collect();
    // (the points are re-read from their printed form, as the driver read them)
    let pts: Vec<(f64, Vec<f64>, Vec<f64>)> = pts
        .iter()
        .map(|(t, x, v)| {
            let r = |a: f64| format!("{a:e}").parse::<f64>().unwrap();
            (
                r(*t),
                x.iter().map(|&a| r(a)).collect(),
                v.iter().map(|&a| r(a)).collect(),
            )
        })
        .collect();
    let want = native(sys, &pts);
    assert_eq!(got.len(), want.len(), "{name}: number of values");
    let scale = want.iter().fold(
        0.0f64,
        |a, b| if b.is_finite() { a.max(b.abs()) } else { a },
    );
    let mut worst = 0.0f64;
    // Nonlinear loops are solved by Newton to a relative step of 1e-12 in both, from
    // warm starts with different rounding histories: their results agree to that
    // tolerance (amplified by the loop's conditioning), not to the last bits.
    let rel = if sys.report.loops.iter().any(|l| l.newton) {
        1e-9
    } else {
        1e-12
    };
    for (k, (a, b)) in got.iter().zip(&want).enumerate() {
        if a.is_nan() && b.is_nan() {
            continue;
        }
        let err = (a - b).abs() / (a.abs().max(b.abs()) + 1e-300);
        // values that are sums cancelling to (almost) nothing are compared to the
        // size of the terms around them: 1e-14 of the largest value of the model
        let ok = a == b || err <= rel || (a - b).abs() <= 1e-14 * scale;
        assert!(
            ok,
            "{name}: value {k}: C {a:e}, native {b:e} (relative {err:e})"
        );
        if (a - b).abs() > 1e-14 * scale {
            worst = worst.max(err);
        }
    }
    eprintln!(
        "{name}: {} values, worst relative difference {worst:e}",
        got.len()
    );
}

#[test]
fn generated_c_matches_the_native_system_for_every_example() {
    let tmp = tempfile::tempdir().unwrap();
    for path in example_models() {
        let model = powerbond::model::load(&path).unwrap();
        let mut sys = compile(&model, &CompileOptions::default()).unwrap();
        let code = generate(&model, &sys).unwrap();
        // deterministic: a second export of a fresh compilation is the same bytes
        let sys2 = compile(&model, &CompileOptions::default()).unwrap();
        assert_eq!(code, generate(&model, &sys2).unwrap(), "{}", path.display());
        let dir = tmp.path().join(&code.prefix);
        std::fs::create_dir_all(&dir).unwrap();
        let exe = build_driver(&dir, &code);
        compare(&code.prefix, &sys, &exe, &[], 0x9e3779b97f4a7c15);
        // a parameter changed in C and natively: the first given (non-derived) one
        // that matters, scaled by 1.1; derived parameters and x0 follow
        let names = sys.param_names().to_vec();
        let values = sys.param_values().to_vec();
        if let Some(i) = (0..names.len()).find(|&i| values[i] != 0.0 && values[i].is_finite()) {
            let val = values[i] * 1.1;
            sys.set_param(&names[i], val).unwrap();
            let val = format!("{val:e}").parse::<f64>().unwrap();
            sys.set_param(&names[i], val).unwrap();
            compare(
                &format!("{} with {}", code.prefix, names[i]),
                &sys,
                &exe,
                &[(i, val)],
                7,
            );
        }
    }
}

/// The FMU's sources (model and FMI 3.0 / 2.0 wrapper) compile under -Werror too, for a
/// model with events, time events and tables (the shaker) and one with nonlinear loops.
#[test]
fn fmu_sources_compile_cleanly() {
    use powerbond::export::fmu::{fmu_files, FmiVersion, FmuOptions};
    let tmp = tempfile::tempdir().unwrap();
    for m in [
        "examples/shaker/models/simplified.toml",
        "examples/verification/tank_two_orifices.toml",
    ] {
        for (fmi, version) in [(FmiVersion::V3, "3.0"), (FmiVersion::V2, "2.0")] {
            let model = powerbond::model::load(&root().join(m)).unwrap();
            let sys = compile(&model, &CompileOptions::default()).unwrap();
            let opts = FmuOptions {
                fmi,
                ..FmuOptions::default()
            };
            let f = fmu_files(&model, &sys, &opts).unwrap();
            let pf = &f.code.prefix;
            let d = tmp.path();
            std::fs::write(d.join(format!("{pf}.h")), &f.code.header).unwrap();
            std::fs::write(d.join(format!("{pf}.c")), &f.code.source).unwrap();
            std::fs::write(d.join(&f.wrapper_name), &f.wrapper).unwrap();
            let out = Command::new(cc())
                .args([
                    "-std=c99",
                    "-Wall",
                    "-Wextra",
                    "-pedantic",
                    "-Werror",
                    "-O2",
                    "-fPIC",
                ])
                .args(["-shared", "-o"])
                .arg(d.join(format!("{pf}.so")))
                .arg(d.join(&f.wrapper_name))
                .arg(d.join(format!("{pf}.c")))
                .arg("-lm")
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{m} FMI {version}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert!(f.description.contains(&format!("fmiVersion=\"{version}\"")));
            assert!(!f.description.contains("&&"));
            // FMI 3 lists its sources for the importer's build
            if fmi == FmiVersion::V3 {
                let bd = f.build_description.as_deref().unwrap();
                assert!(bd.contains(&format!("<SourceFile name=\"{pf}.c\"/>")));
                assert!(bd.contains("<SourceFile name=\"fmi3.c\"/>"));
            } else {
                assert!(f.build_description.is_none());
            }
        }
    }
}

#[test]
fn xml_escaping_covers_the_special_characters() {
    use powerbond::export::fmu::xml_escape;
    assert_eq!(
        xml_escape("a<b & c>\"d\" 'e'"),
        "a&lt;b &amp; c&gt;&quot;d&quot; &apos;e&apos;"
    );
    assert_eq!(xml_escape("x\u{1}y"), "x y");
}
