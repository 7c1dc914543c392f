//! What the front-ends (the CLI, Python) share from the library since the CLI became a
//! thin layer (issue #13): the operating point of a model's linear analysis, the output
//! check before it, and the files of a linear model. Checked against the closed form of
//! an RC discharge, q(t) = q0 exp(-t / (R C)), and its linear model dq/dt = -q / (R C).

use powerbond::analysis::report::{matrices_text, model_files, ModelFileFormat};
use powerbond::analysis::{
    check_outputs, linearize, AnalysisError, Matrix, OperatingPoint, OperatingPointRequest,
};
use powerbond::compile::{compile, CompileOptions};
use powerbond::experiment::{operating_point, OperatingPointError};

/// The RC discharge (R = 2 Ohm, C = 0.5 F: RC = 1 s) with a voltage source `E` in series,
/// so that it has an input; `sim` is its [simulation] section.
fn rc(sim: &str) -> powerbond::graph::Model {
    let text = format!(
        r#"
[model]
name = "rc"
[parameters]
R = "2 Ohm"
C = "0.5 F"
[elements]
E = {{ type = "Se", effort = "0 V", domain = "electrical" }}
J = {{ type = "1" }}
C1 = {{ type = "C", C = "C", q0 = "1 C" }}
R1 = {{ type = "R", R = "R" }}
[bonds]
b0 = "E -> J"
b1 = "J -> C1"
b2 = "J -> R1"
[outputs]
q = "C1.q"
i = "R1.f"
[simulation]
{sim}
"#
    );
    powerbond::model::load_str("rc.toml", &text).expect("the RC model")
}

fn request(at: OperatingPoint) -> OperatingPointRequest {
    OperatingPointRequest {
        at,
        ..Default::default()
    }
}

#[test]
fn operating_points_match_the_closed_form() {
    let model = rc("t_start = 0.5\nt_end = 5.0\ndt_out = 0.01\nrtol = 1e-10\natol = 1e-12");
    let sys = compile(&model, &CompileOptions::default()).expect("compiles");
    // the initial state at the start time
    let p = operating_point(&model, &sys, &request(OperatingPoint::Initial)).unwrap();
    assert_eq!(
        (p.t, p.x.as_slice(), p.what.as_str()),
        (0.5, &[1.0][..], "the initial state")
    );
    // the state of a simulation 1.5 s after the start: q0 exp(-1.5)
    let p = operating_point(&model, &sys, &request(OperatingPoint::Time(2.0))).unwrap();
    assert_eq!(p.t, 2.0);
    let want = (-1.5f64).exp();
    assert!((p.x[0] - want).abs() < 1e-8, "{} against {want}", p.x[0]);
    // the steady state: the capacitor discharged
    let p = operating_point(&model, &sys, &request(OperatingPoint::Steady)).unwrap();
    assert!(p.x[0].abs() < 1e-9, "{:?}", p.x);
    // a request that is invalid in itself
    let bad = OperatingPointRequest {
        hold: vec!["C1.q".into()],
        ..Default::default()
    };
    assert!(matches!(
        operating_point(&model, &sys, &bad),
        Err(OperatingPointError::Analysis(
            AnalysisError::InvalidArgument(_)
        ))
    ));
}

#[test]
fn only_a_point_that_simulates_needs_runnable_settings() {
    // rtol 2 (read, but not below 1) cannot run: the initial state is still there, a
    // simulated one is not
    let model = rc("t_end = 5.0\ndt_out = 0.01\nrtol = 2.0");
    let sys = compile(&model, &CompileOptions::default()).expect("compiles");
    assert!(operating_point(&model, &sys, &request(OperatingPoint::Initial)).is_ok());
    let e = operating_point(&model, &sys, &request(OperatingPoint::Time(1.0))).unwrap_err();
    assert!(matches!(e, OperatingPointError::Options(_)), "{e:?}");
    // the library's error keeps its class: bad input
    assert_eq!(
        powerbond::Error::from(e).class(),
        powerbond::Class::BadInput
    );
}

#[test]
fn outputs_are_checked_by_name() {
    let model = rc("t_end = 1.0");
    let sys = compile(&model, &CompileOptions::default()).expect("compiles");
    assert_eq!(check_outputs(&sys, &["q", "i"]), Ok(()));
    assert_eq!(check_outputs(&sys, &[]), Ok(()));
    assert_eq!(
        check_outputs(&sys, &["q", "v"]),
        Err(AnalysisError::UnknownOutput {
            name: "v".into(),
            known: "q, i".into()
        })
    );
}

#[test]
fn the_files_of_a_linear_model() {
    let model = rc("t_end = 1.0");
    let sys = compile(
        &model,
        &CompileOptions {
            inputs: vec!["E".into()],
            ..Default::default()
        },
    )
    .expect("compiles");
    let lm = linearize(&sys, 0.0, sys.x0(), &["q"]).expect("linearises");
    // dq/dt = (E - q / C) / R: A = -1/(R C) = -1 1/s, B = 1/R = 0.5 A/V
    assert!((lm.a[0][0] + 1.0).abs() < 1e-12, "{:?}", lm.a);
    assert!((lm.b[0][0] - 0.5).abs() < 1e-12, "{:?}", lm.b);
    let csv = model_files(&lm, ModelFileFormat::Csv);
    let names: Vec<&str> = csv.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["_A.csv", "_B.csv", "_C.csv", "_D.csv", "_op.csv"]);
    for (m, (_, text)) in [Matrix::A, Matrix::B, Matrix::C, Matrix::D]
        .iter()
        .zip(&csv)
    {
        assert_eq!(*text, lm.to_csv(*m));
    }
    assert!(
        csv[4].1.starts_with("kind,name,value\nt,time,0\n"),
        "{}",
        csv[4].1
    );
    assert!(csv[4].1.contains("\nx,C1.q,1\n"), "{}", csv[4].1);
    assert_eq!(
        model_files(&lm, ModelFileFormat::Text),
        [(".txt".to_string(), matrices_text(&lm))]
    );
    assert_eq!(
        model_files(&lm, ModelFileFormat::Matlab),
        [(".m".to_string(), lm.to_matlab())]
    );
    assert_eq!(
        model_files(&lm, ModelFileFormat::Python),
        [(".py".to_string(), lm.to_python())]
    );
}
