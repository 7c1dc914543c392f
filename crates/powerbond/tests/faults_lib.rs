//! Library side of issue #20: a run stopped by its cancel flag keeps its rows; sweep
//! metrics in a signal's unit carry the output's unit.

use powerbond::solve::{Method, SolveError, SolverOptions};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

const RC: &str = r#"
[model]
name = "rc"
[parameters]
R = "1 Ohm"
C = "1 F"
[elements]
J = { type = "0" }
C1 = { type = "C", C = "C", q0 = "1 C", domain = "electrical" }
R1 = { type = "R", R = "R" }
[bonds]
b1 = "J -> C1"
b2 = "J -> R1"
[outputs]
q = "C1.q"
v = "C1.e"
"#;

#[test]
fn a_cancelled_solve_stops_with_the_rows_it_computed() {
    let model = powerbond::model::load_str("rc.toml", RC).unwrap();
    let sys = powerbond::compile::compile(&model, &Default::default()).unwrap();
    let cancel = Arc::new(AtomicBool::new(false));
    let opts = SolverOptions {
        // about 10^10 RK4 steps: minutes of work unless stopped
        method: Method::FixedStep {
            scheme: powerbond::solve::FixedScheme::Rk4,
            h: 1e-8,
        },
        t_end: 100.0,
        dt_out: 1e-3,
        max_steps: usize::MAX,
        cancel: Some(Arc::clone(&cancel)),
        ..Default::default()
    };
    let setter = {
        let c = Arc::clone(&cancel);
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(300));
            c.store(true, Ordering::Relaxed);
        })
    };
    let r = powerbond::sim::simulate(&sys, &opts);
    setter.join().unwrap();
    let Some(SolveError::Interrupted { t }) = r.error else {
        panic!("expected an interruption, got {:?}", r.error)
    };
    assert!(t < 100.0 && r.t.len() >= 2, "t = {t}, {} rows", r.t.len());
    assert!(r
        .error
        .as_ref()
        .unwrap()
        .to_string()
        .starts_with("interrupted at t = "));
    // the rows kept are the solution: q(t) = exp(-t / (R C))
    for (tk, q) in r.t.iter().zip(r.column("q").unwrap()) {
        assert!((q - (-tk).exp()).abs() < 1e-9, "q({tk}) = {q}");
    }
    // a flag set before the start stops at once with the initial row
    let r = powerbond::sim::simulate(&sys, &opts);
    assert!(matches!(r.error, Some(SolveError::Interrupted { .. })));
    assert!(r.t.len() <= 2);
}

#[test]
fn sweep_metrics_of_a_signal_carry_the_outputs_unit() {
    use powerbond::experiment::{read_experiment_str, EmbeddedSource};
    use powerbond::sweep::{Sweep, SweepSpec};
    static FILES: &[(&str, &str)] = &[("rc.toml", RC)];
    let text = "[experiment]\nname = \"e\"\nmodel = \"rc.toml\"\n[[acceptance]]\nmetric = \"final\"\nsignal = \"q\"\nmax = 1\n[[acceptance]]\nmetric = \"max\"\nsignal = \"v\"\nmax = 2\n[[acceptance]]\nmetric = \"rise_time\"\nsignal = \"q\"\nmax = 1\n";
    let ex = read_experiment_str("e.toml", text).unwrap();
    let source = EmbeddedSource { files: FILES };
    let sw = Sweep::new(SweepSpec {
        vary: vec!["R=1,2".into()],
        ..SweepSpec::new(&ex, &source, text)
    })
    .unwrap();
    // q is a charge (coulomb), v = C1.e a voltage; rise time is in s whatever the signal
    assert_eq!(sw.metric_units, ["C", "V", "s"]);
}
