//! A model with no state at all (a source driving a resistor, a signal chain without
//! integrators) has nothing to integrate: every method gives its outputs on the output
//! grid exactly, against the closed form (a stateless run used to reach the ODE solver
//! with a 0 x 0 system and fail with its panic message).

use powerbond::compile::{compile, CompileOptions};
use powerbond::sim::simulate;
use powerbond::solve::{FixedScheme, Method, SolverOptions};

const MODEL: &str = r#"
[model]
name = "static_bench"

[parameters]
R = "2 Ohm"

[signals]
u = { type = "sine", amplitude = 3, frequency = 2 }

[elements]
S = { type = "MSe", effort = "u", domain = "electrical" }
J = { type = "1" }
R1 = { type = "R", R = "R" }

[bonds]
b1 = "S -> J"
b2 = "J -> R1"

[outputs]
i = "R1.f"
p = "R1.e * R1.f"
"#;

#[test]
fn a_stateless_model_gives_its_outputs_exactly_on_the_grid_for_every_method() {
    let model = powerbond::model::load_str("static_bench.toml", MODEL).unwrap();
    let sys = compile(&model, &CompileOptions::default()).unwrap();
    assert_eq!(sys.n_states(), 0);
    let methods = [
        Method::Auto,
        Method::Bdf,
        Method::Explicit,
        Method::Esdirk,
        Method::TrBdf2,
        Method::FixedStep {
            scheme: FixedScheme::Rk4,
            h: 1e-3,
        },
    ];
    for method in methods {
        let opts = SolverOptions {
            method,
            t_end: 1.0,
            dt_out: 0.01,
            ..Default::default()
        };
        let r = simulate(&sys, &opts);
        assert!(r.error.is_none(), "{method:?}: {:?}", r.error);
        assert_eq!(r.t.len(), 101, "{method:?}");
        let i = r.column("i").unwrap();
        let p = r.column("p").unwrap();
        for (k, &t) in r.t.iter().enumerate() {
            assert!(
                (t - k as f64 * 0.01).abs() < 1e-12,
                "{method:?} t[{k}] = {t}"
            );
            let u = 3.0 * (2.0 * std::f64::consts::PI * 2.0 * t).sin();
            assert!(
                (i[k] - u / 2.0).abs() < 1e-12,
                "{method:?} i({t}) = {}",
                i[k]
            );
            assert!(
                (p[k] - u * u / 2.0).abs() < 1e-12,
                "{method:?} p({t}) = {}",
                p[k]
            );
        }
    }
}
