//! The convergence check (issue #14, section 3): it flags a run whose outputs change when
//! the tolerance is tightened (the cavitating servo with the old cavitation floor
//! s_min = 1e-3 Pa, an ill-conditioned chamber law) and stays quiet on a
//! well-conditioned model (an RC discharge).

use powerbond::compile::{compile, CompileOptions, System};
use powerbond::model::{load, load_str};
use powerbond::solve::{Method, SolverOptions};
use powerbond::verify::{self, VerifyOptions};
use std::path::PathBuf;

fn servo() -> (System, SolverOptions) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/validation/cavitating_servo/servo.toml");
    let model = load(&path).unwrap_or_else(|e| panic!("{e}"));
    let sys = compile(&model, &CompileOptions::default()).unwrap();
    let opts = SolverOptions {
        method: Method::Bdf,
        rtol: 1e-6,
        atol: sys.absolute_tolerances(&model.sim.atol, 1e-6),
        t_end: model.sim.t_end,
        dt_out: model.sim.dt_out,
        ..SolverOptions::default()
    };
    (sys, opts)
}

#[test]
fn flags_the_servo_with_the_old_cavitation_floor() {
    let (mut sys, opts) = servo();
    sys.set_param("cyl.s_min", 1e-3).unwrap();
    let opts = SolverOptions {
        atol: opts.atol.clone(),
        ..opts
    };
    let report = verify::check(&sys, &opts, &VerifyOptions::default()).unwrap();
    eprintln!("{report}");
    let w = report.warnings();
    assert!(!w.is_empty(), "{report}");
    let p_a = w
        .iter()
        .find(|w| w.name == "verify.p_A")
        .expect("p_A flagged");
    assert!(p_a.extreme > 1e-2, "{p_a:?}");
    assert_eq!(p_a.limit, 1e-3);
    assert!(p_a.first_t > 0.0 && p_a.first_t <= 3.0);
    assert!(p_a.message.contains("p_A") && p_a.message.contains("not converged"));
    // With another method as the reference, too.
    let other = VerifyOptions {
        method: Some(Method::Esdirk),
        ..VerifyOptions::default()
    };
    let r2 = verify::check(&sys, &opts, &other).unwrap();
    assert_eq!(r2.reference_method, Method::Esdirk);
    assert!(!r2.warnings().is_empty(), "{r2}");
}

#[test]
fn the_servo_with_the_default_floor_converges() {
    let (sys, opts) = servo();
    let report = verify::check(
        &sys,
        &opts,
        &VerifyOptions {
            threshold: 1e-2,
            ..VerifyOptions::default()
        },
    )
    .unwrap();
    eprintln!("{report}");
    assert!(report.warnings().is_empty(), "{report}");
}

#[test]
fn quiet_on_an_rc_discharge_and_the_differences_are_small() {
    let text = r#"
[model]
name = "rc"
[elements]
C1 = { type = "C", C = "1 F", q0 = "1 C", domain = "electrical" }
R1 = { type = "R", R = "1 Ohm" }
[bonds]
b1 = "C1 -> R1"
[outputs]
v = "C1.e"
i = "R1.f"
"#;
    let model = load_str("rc.toml", text).unwrap();
    let sys = compile(&model, &CompileOptions::default()).unwrap();
    for method in [Method::Bdf, Method::Esdirk, Method::TrBdf2, Method::Auto] {
        let opts = SolverOptions {
            method,
            t_end: 5.0,
            dt_out: 0.05,
            rtol: 1e-6,
            atol: vec![1e-9],
            ..SolverOptions::default()
        };
        let report = verify::check(&sys, &opts, &VerifyOptions::default()).unwrap();
        assert!(report.warnings().is_empty(), "{method}: {report}");
        assert_eq!(report.outputs.len(), 2);
        assert_eq!(report.instants, 101);
        // The difference of the runs is bounded by the error of the checked run, which
        // is compared with the closed form v = exp(-t).
        let run = powerbond::sim::simulate(&sys, &opts);
        let v = run.column("v").unwrap();
        let err = run
            .t
            .iter()
            .zip(&v)
            .map(|(t, v)| (v - (-t).exp()).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-3, "{method}: {err}");
        assert!(
            report.outputs[0].absolute <= 2.0 * err + 1e-9,
            "{method}: {report}"
        );
    }
}

#[test]
fn bad_options_are_errors() {
    let text = "[model]\nname = \"x\"\n[signals]\ns = { type = \"sine\", amplitude = 1, frequency = \"1 Hz\" }\n[outputs]\ny = \"s\"\n";
    let model = load_str("x.toml", text).unwrap();
    let sys = compile(&model, &CompileOptions::default()).unwrap();
    let opts = SolverOptions::default();
    for v in [
        VerifyOptions {
            factor: 1.0,
            ..Default::default()
        },
        VerifyOptions {
            threshold: 0.0,
            ..Default::default()
        },
        VerifyOptions {
            method: Some(Method::Auto),
            ..Default::default()
        },
    ] {
        assert!(matches!(
            verify::check(&sys, &opts, &v),
            Err(verify::VerifyError::Options(_))
        ));
    }
}
