//! The library surface a second front-end uses (issue #13): operating points and the
//! frequency chain in `analysis`, solver options from a model in one function, the one
//! error type with places, sweeps from Rust, experiments from paths. Every figure is
//! checked against a closed form written here.

use powerbond::analysis::{
    self, find_operating_point, frequency_response, parse_operating_point, FrequencyRequest,
    OperatingPoint, OperatingPointRequest, Response,
};
use powerbond::experiment::{
    check_options, from_path, read_experiment_str, solver_options, EmbeddedSource, SimOverrides,
};
use powerbond::sweep::{self, metric_unit, Sweep, SweepRunOptions, SweepSpec};
use powerbond::{Class, CompileOptions, Error};
use std::path::PathBuf;

/// A source V charging C through R (series, on a 1-junction): q(t) = C V (1 - exp(-t/RC)).
const RC_SOURCE: &str = r#"
[model]
name = "rc_source"
[parameters]
R = "2 Ohm"
C = "0.5 F"
V = "3 V"
[elements]
S = { type = "Se", effort = "V", domain = "electrical" }
J = { type = "1" }
R1 = { type = "R", R = "R" }
C1 = { type = "C", C = "C" }
[bonds]
b0 = "S -> J"
b1 = "J -> R1"
b2 = "J -> C1"
[outputs]
vc = "C1.e"
[simulation]
t_end = 5.0
dt_out = 0.01
rtol = 1e-10
atol = 1e-12
"#;

fn rc() -> (powerbond::Model, powerbond::System) {
    let model = powerbond::load_str("rc_source.toml", RC_SOURCE).expect("model");
    let sys = powerbond::compile::compile(&model, &CompileOptions::default()).expect("compiles");
    (model, sys)
}

#[test]
fn operating_points_match_the_rc_closed_form() {
    let (model, sys) = rc();
    let opts = solver_options(&model, &sys, &SimOverrides::default()).unwrap();
    let (r, c, v) = (2.0, 0.5, 3.0);
    let at = |at: OperatingPoint| {
        find_operating_point(
            &sys,
            &OperatingPointRequest {
                at,
                ..Default::default()
            },
            &opts,
        )
        .unwrap()
    };
    let initial = at(OperatingPoint::Initial);
    assert_eq!((initial.t, initial.x.clone()), (0.0, vec![0.0]));
    let steady = at(OperatingPoint::Steady);
    assert!((steady.x[0] - c * v).abs() < 1e-9, "{:?}", steady.x);
    assert!(steady.notes[0].starts_with("steady state found by Newton"));
    let timed = at(OperatingPoint::Time(1.0));
    let exact = c * v * (1.0 - (-1.0 / (r * c)).exp());
    assert_eq!(timed.t, 1.0);
    assert!(
        (timed.x[0] - exact).abs() < 1e-7,
        "{} vs {exact}",
        timed.x[0]
    );
    assert_eq!(timed.what, "the state of a simulation at t = 1 s");
    // A settled start gives the same steady state.
    let settled = find_operating_point(
        &sys,
        &OperatingPointRequest {
            at: OperatingPoint::Steady,
            hold: vec![],
            settle: Some(2.0),
        },
        &opts,
    )
    .unwrap();
    assert!((settled.x[0] - c * v).abs() < 1e-9);
}

#[test]
fn operating_point_requests_are_checked() {
    let bad = [
        OperatingPointRequest {
            at: OperatingPoint::Initial,
            hold: vec!["C1.q".into()],
            settle: None,
        },
        OperatingPointRequest {
            at: OperatingPoint::Time(0.5),
            hold: vec![],
            settle: Some(1.0),
        },
        OperatingPointRequest {
            at: OperatingPoint::Steady,
            hold: vec![],
            settle: Some(0.0),
        },
    ];
    for r in bad {
        let e = r.validate().expect_err("rejected");
        assert_eq!(powerbond::error::analysis_class(&e), Class::BadInput, "{e}");
    }
    assert_eq!(
        parse_operating_point("t=2 s"),
        Ok(OperatingPoint::Time(2.0))
    );
    assert_eq!(parse_operating_point(" steady"), Ok(OperatingPoint::Steady));
    assert!(parse_operating_point("t=soon").is_err());
    assert!(parse_operating_point("later").is_err());
}

#[test]
fn the_frequency_chain_matches_the_mass_spring_damper_transfer_function() {
    // F -> x of m x'' + b x' + k x = F: H(jw) = 1 / (k - m w^2 + j b w).
    let (m, b, k) = (2.0, 4.0, 200.0);
    let model = powerbond::load_str(
        "msd.toml",
        r#"
        [model]
        name = "msd"
        [parameters]
        m = "2 kg"
        b = "4 N*s/m"
        k = "200 N/m"
        [elements]
        F = { type = "Se", effort = "0 N", domain = "translation" }
        J = { type = "1" }
        M = { type = "I", I = "m" }
        K = { type = "C", C = "1/k" }
        D = { type = "R", R = "b" }
        [bonds]
        b0 = "F -> J"
        b1 = "J -> M"
        b2 = "J -> K"
        b3 = "J -> D"
        [outputs]
        x = "K.q"
        "#,
    )
    .unwrap();
    let sys = powerbond::compile::compile(
        &model,
        &CompileOptions {
            inputs: vec!["F".into()],
            ..Default::default()
        },
    )
    .unwrap();
    let req = FrequencyRequest {
        input: "F".into(),
        output: "x".into(),
        rates: vec![],
        response: Response::Direct,
        f_min: 0.1,
        f_max: 100.0,
        points: 50,
    };
    let fa = frequency_response(&sys, 0.0, sys.x0(), &req).unwrap();
    assert_eq!(fa.output, "x");
    assert_eq!(fa.model, fa.closed_loop);
    assert_eq!(fa.response.frequency_hz.len(), 50);
    for (i, f) in fa.response.frequency_hz.iter().enumerate() {
        let w = 2.0 * std::f64::consts::PI * f;
        let (re, im) = (k - m * w * w, b * w);
        let mag_db = -10.0 * (re * re + im * im).log10();
        let phase = -im.atan2(re).to_degrees();
        assert!(
            (fa.response.magnitude_db[i] - mag_db).abs() < 1e-9,
            "{f} Hz"
        );
        assert!((fa.response.phase_deg[i] - phase).abs() < 1e-7, "{f} Hz");
    }
    // An unknown output is a bad request.
    let e = frequency_response(
        &sys,
        0.0,
        sys.x0(),
        &FrequencyRequest {
            output: "y".into(),
            ..req
        },
    )
    .unwrap_err();
    assert_eq!(Error::from(e).class(), Class::BadInput);
}

#[test]
fn solver_options_take_the_model_defaults_and_the_overrides() {
    let (model, sys) = rc();
    let o = solver_options(&model, &sys, &SimOverrides::default()).unwrap();
    assert_eq!((o.t0, o.t_end, o.dt_out, o.rtol), (0.0, 5.0, 0.01, 1e-10));
    assert_eq!(o.atol, vec![1e-12]);
    let o = solver_options(
        &model,
        &sys,
        &SimOverrides {
            t_end: Some(2.0),
            rtol: Some(1e-6),
            atol: Some(powerbond::graph::Atol::Value(1e-8)),
            max_steps: Some(77),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!((o.t_end, o.rtol, o.max_steps), (2.0, 1e-6, 77));
    assert_eq!(o.atol, vec![1e-8]);
    // Checked once, here: before the start, no interval, too many points.
    for (ov, msg) in [
        (
            SimOverrides {
                t_end: Some(-1.0),
                ..Default::default()
            },
            "after the start time",
        ),
        (
            SimOverrides {
                dt_out: Some(0.0),
                ..Default::default()
            },
            "must be positive",
        ),
        (
            SimOverrides {
                t_end: Some(1e3),
                dt_out: Some(1e-6),
                ..Default::default()
            },
            "more than 1e8 output points",
        ),
    ] {
        let e = solver_options(&model, &sys, &ov).unwrap_err();
        assert!(e.to_string().contains(msg), "{e}");
        assert_eq!(Error::from(e).class(), Class::BadInput);
    }
    let mut o = solver_options(&model, &sys, &SimOverrides::default()).unwrap();
    o.atol = vec![0.0];
    let e = check_options(&o, sys.state_names()).unwrap_err();
    assert!(e.to_string().contains("the state C1.q"), "{e}");
}

#[test]
fn compile_errors_carry_the_place_of_the_element() {
    let text = "[model]\nname = \"bad\"\n\n[elements]\nS1 = { type = \"Se\", effort = \"1 V\", domain = \"electrical\" }\nS2 = { type = \"Se\", effort = \"2 V\" }\nJ  = { type = \"0\" }\nR1 = { type = \"R\", R = 1.0 }\n\n[bonds]\nb1 = \"S1 -> J\"\nb2 = \"S2 -> J\"\nb3 = \"J -> R1\"\n";
    let model = powerbond::load_str("conflict.toml", text).unwrap();
    let e = powerbond::error::compile_placed(&model, &CompileOptions::default()).unwrap_err();
    let loc = e.loc().expect("a place").clone();
    assert_eq!(
        (loc.file.as_str(), loc.line, loc.col),
        ("conflict.toml", 5, 1)
    );
    assert!(
        e.to_string()
            .starts_with("conflict.toml:5:1: causality: causal conflict"),
        "{e}"
    );
    assert_eq!(e.class(), Class::BadInput);
    // Every stage converts into the one error type with its class.
    let model_err = powerbond::load_str("m.toml", "[model]\nname = 1\n").unwrap_err();
    assert_eq!(Error::from(model_err).class(), Class::BadInput);
    let solve = powerbond::solve::SolveError::InvalidOptions("x".into());
    assert_eq!(Error::from(solve).class(), Class::BadInput);
    let failed = analysis::AnalysisError::Simulation("diverged".into());
    assert_eq!(Error::from(failed).class(), Class::Failed);
}

static MSD: &[(&str, &str)] = &[(
    "msd.toml",
    r#"
    [model]
    name = "msd"
    [parameters]
    m = "1 kg"
    k = "100 N/m"
    b = "5 N*s/m"
    [elements]
    F = { type = "Se", effort = "1 N", domain = "translation" }
    J = { type = "1" }
    M = { type = "I", I = "m" }
    K = { type = "C", C = "1/k" }
    D = { type = "R", R = "b" }
    [bonds]
    b0 = "F -> J"
    b1 = "J -> M"
    b2 = "J -> K"
    b3 = "J -> D"
    [outputs]
    x = "K.q"
    [simulation]
    t_end = 20.0
    dt_out = 0.001
    rtol = 1e-8
    atol = 1e-12
    "#,
)];

const DAMPING: &str = r#"
[experiment]
name = "damping"
model = "msd.toml"
[[acceptance]]
metric = "overshoot_percent"
signal = "x"
max = 100
[[acceptance]]
metric = "final"
signal = "x"
target = 0.01
tol_percent = 5
"#;

#[test]
fn sharded_sweeps_merge_into_the_whole_sweep() {
    let ex = read_experiment_str("damping.toml", DAMPING).unwrap();
    let source = EmbeddedSource { files: MSD };
    let spec = |shard| SweepSpec {
        vary: vec!["b=2,4,8,12,16".into()],
        shard,
        ..SweepSpec::new(&ex, &source, DAMPING)
    };
    let whole = Sweep::new(spec(None)).unwrap();
    assert_eq!(whole.metrics, ["overshoot_percent(x)", "final(x)"]);
    assert_eq!(whole.units, ["kg/s"]);
    // The overshoot's unit is the metric's; the final value's is its signal's, the
    // output's unit inferred from the model (x = K.q of a translational C: m), never
    // guessed from the name x.
    assert_eq!(whole.metric_units, ["%", "m"]);
    let mut seen = Vec::new();
    let out = whole
        .run(&SweepRunOptions::default(), &mut |p| seen.push(p.done))
        .unwrap();
    assert_eq!(seen, [1, 2, 3, 4, 5]);
    assert_eq!((out.rows, out.failed), (5, 0));
    let table = sweep::Table::parse(&out.table, "sweep.csv".as_ref()).unwrap();
    assert_eq!(table.metric_unit("overshoot_percent(x)"), "%");
    assert_eq!(table.unit("b"), "kg/s");
    // The textbook overshoot 100 exp(-zeta pi / sqrt(1 - zeta^2)), zeta = b / (2 sqrt(k m)).
    for (b, os) in table
        .column("b")
        .iter()
        .zip(table.column("overshoot_percent(x)"))
    {
        let z: f64 = b / (2.0 * (100.0f64).sqrt());
        let exact = 100.0 * (-z * std::f64::consts::PI / (1.0 - z * z).sqrt()).exp();
        assert!(
            (os - exact).abs() < 1e-3 * exact,
            "b = {b}: {os} vs {exact}"
        );
    }
    let shards: Vec<(sweep::Table, String)> = (1..=2)
        .map(|i| {
            let s = Sweep::new(spec(Some((i, 2)))).unwrap();
            assert_eq!(s.id, whole.id, "the shard is not part of the id");
            let o = s.run(&SweepRunOptions::default(), &mut |_| {}).unwrap();
            (
                sweep::Table::parse(&o.table, s.table_name().as_ref()).unwrap(),
                s.table_name(),
            )
        })
        .collect();
    assert_eq!(shards[0].0.rows.len(), 3);
    let merged = sweep::merge(&shards).unwrap();
    assert!(merged.missing.is_empty() && merged.duplicates.is_empty());
    assert_eq!(merged.text, out.table);
    // A shard alone misses runs.
    let partial = sweep::merge(&shards[..1]).unwrap();
    assert_eq!(partial.missing, [1, 3]);
}

#[test]
fn metric_units_come_from_the_metric_or_its_signal() {
    assert_eq!(metric_unit("overshoot_percent(p_A)", Some("Pa")), "%");
    assert_eq!(metric_unit("settling_time_2(x)", None), "s");
    assert_eq!(metric_unit("settling_time_2(x)_2", None), "s");
    assert_eq!(metric_unit("peak_hz", None), "Hz");
    assert_eq!(metric_unit("phase_margin_deg", None), "deg");
    assert_eq!(metric_unit("max(pressure_chamber)", Some("Pa")), "Pa");
    assert_eq!(metric_unit("max(x)", Some("V")), "V");
    assert_eq!(metric_unit("max(x)", None), "");
}

#[test]
fn experiments_come_from_a_file_or_a_folder_and_never_from_a_model() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaker");
    let from_folder = from_path(&root.join("experiments")).unwrap();
    let from_parent = from_path(&root).unwrap();
    let names = |l: &[powerbond::experiment::Scenario]| {
        l.iter().map(|(e, _)| e.name.clone()).collect::<Vec<_>>()
    };
    assert_eq!(names(&from_folder), names(&from_parent));
    let files = std::fs::read_dir(root.join("experiments")).unwrap().count();
    assert_eq!(from_folder.len(), files);
    let e = from_path(&root.join("models/valve_rig.toml"))
        .err()
        .expect("a model is no experiment");
    assert!(e.to_string().contains("is a model file"), "{e}");
    assert!(e.loc.line > 0, "{e}");
    let e = from_path(&root.join("models"))
        .err()
        .expect("a folder of models");
    assert!(e.to_string().contains("is a model file"), "{e}");
}
