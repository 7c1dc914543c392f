//! Rows streamed to a sink as the solver produces them (`sim::simulate_streaming`,
//! #20 item 5): the same CSV bytes and warnings as the kept result, every number in the
//! CSV reads back to the exact `f64` computed, a failing sink stops the run at that row,
//! and an interrupted run keeps the rows before the interruption.

use powerbond::compile::{compile, CompileOptions, System};
use powerbond::sim::{self, csv::CsvSink, RowSink};
use powerbond::solve::{Method, SolveError, SolverOptions};
use std::path::Path;

fn rc(energy: bool) -> System {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/verification");
    let model = powerbond::model::load(&root.join("rc_discharge.toml")).unwrap();
    compile(
        &model,
        &CompileOptions {
            energy,
            ..Default::default()
        },
    )
    .unwrap()
}

fn opts(method: Method, t_end: f64, dt_out: f64) -> SolverOptions {
    SolverOptions {
        method,
        t_end,
        dt_out,
        rtol: 1e-8,
        atol: vec![1e-10],
        ..Default::default()
    }
}

fn units(sys: &System) -> Vec<&str> {
    sys.output_units().iter().map(sim::Unit::symbol).collect()
}

/// Records every row it is given, and writes it as CSV.
struct Tee {
    csv: CsvSink<Vec<u8>>,
    rows: Vec<(f64, Vec<f64>)>,
}

impl RowSink for Tee {
    fn row(&mut self, t: f64, states: &[f64], outputs: &[f64]) -> std::io::Result<()> {
        self.rows.push((t, outputs.to_vec()));
        self.csv.row(t, states, outputs)
    }
}

#[test]
fn streamed_rows_equal_the_kept_result() {
    // adaptive; and a fixed step beyond RK4's stability (h |lambda| = 3 > 2.78) with the
    // energy columns, so that the warnings gathered on the way are not empty
    for (method, energy) in [
        (Method::Bdf, false),
        (Method::Bdf, true),
        ("rk4:3".parse().unwrap(), true),
    ] {
        let sys = rc(energy);
        let o = opts(method, 30.0, 0.01);
        let kept = sim::simulate(&sys, &o);
        let mut expected = Vec::new();
        kept.write_csv(&mut expected).unwrap();

        let mut tee = Tee {
            csv: CsvSink::new(Vec::new(), sys.output_names(), &units(&sys)).unwrap(),
            rows: Vec::new(),
        };
        let s = sim::simulate_streaming(&sys, sys.x0(), &o, None, &mut tee);
        assert!(s.result.error.is_none(), "{:?}", s.result.error);
        assert!(s.result.t.is_empty() && s.result.rows.is_empty() && s.result.states.is_empty());
        assert_eq!(s.rows, kept.t.len());
        assert_eq!(s.last_t, kept.t.last().copied());
        assert_eq!(s.result.warnings, kept.warnings, "{method}");
        if method != Method::Bdf {
            assert!(
                s.result
                    .warnings
                    .iter()
                    .any(|w| w.name == "fixed_step.stability"),
                "{:?}",
                s.result.warnings
            );
        }
        let got = tee.csv.into_inner().unwrap();
        assert!(
            got == expected,
            "{method}: the streamed CSV differs from the kept one"
        );

        // every number written reads back to the exact f64 that was computed
        let text = String::from_utf8(got).unwrap();
        let mut lines = text.lines();
        lines.next(); // header
        let mut n = 0;
        for (line, (t, row)) in lines.zip(&tee.rows) {
            let vals: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
            assert_eq!(vals[0].to_bits(), t.to_bits(), "{line}");
            for (v, r) in vals[1..].iter().zip(row) {
                assert!(
                    v.to_bits() == r.to_bits() || (v.is_nan() && r.is_nan()),
                    "{v} vs {r} in {line}"
                );
            }
            n += 1;
        }
        assert_eq!(n, tee.rows.len());
    }
}

#[test]
fn every_number_form_reads_back_exactly() {
    // a spread of bit patterns: subnormals, the extremes, integers, -0, non-finite
    let mut specials = vec![
        0.0,
        -0.0,
        1.0,
        -1.0,
        0.1,
        1e-7,
        1e16,
        1e21,
        1e300,
        -1e-300,
        f64::MIN_POSITIVE,
        5e-324,
        f64::MAX,
        f64::MIN,
        f64::EPSILON,
        123456789.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    for _ in 0..200_000 {
        // xorshift64*
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        specials.push(f64::from_bits(x.wrapping_mul(0x2545_F491_4F6C_DD1D)));
    }
    let mut line = String::new();
    for v in specials {
        line.clear();
        sim::csv::push_number(&mut line, v);
        let back: f64 = line.parse().unwrap_or_else(|e| panic!("{line}: {e}"));
        if v.is_nan() {
            assert!(back.is_nan(), "{line}");
        } else {
            assert_eq!(back.to_bits(), v.to_bits(), "{v:e} written as {line}");
        }
        // integral values as Rust writes them (no ".0")
        if v.is_finite() && v.fract() == 0.0 && v.abs() < 1e15 {
            assert_eq!(line, format!("{v}"));
        }
    }
}

/// A sink that refuses its `fail_at`-th row (0-based).
struct Failing {
    fail_at: usize,
    seen: Vec<f64>,
}

impl RowSink for Failing {
    fn row(&mut self, t: f64, _: &[f64], _: &[f64]) -> std::io::Result<()> {
        if self.seen.len() == self.fail_at {
            return Err(std::io::Error::other("disk full"));
        }
        self.seen.push(t);
        Ok(())
    }
}

#[test]
fn a_failing_sink_stops_the_run_at_its_row() {
    let sys = rc(false);
    let o = opts(Method::Bdf, 5.0, 0.01);
    for fail_at in [0, 1, 137] {
        let mut sink = Failing {
            fail_at,
            seen: Vec::new(),
        };
        let s = sim::simulate_streaming(&sys, sys.x0(), &o, None, &mut sink);
        assert_eq!(s.rows, fail_at);
        assert_eq!(sink.seen.len(), fail_at);
        let t_fail = o.t0 + fail_at as f64 * o.dt_out;
        match &s.result.error {
            Some(SolveError::Output { t, msg }) => {
                assert!((t - t_fail).abs() < 1e-9, "{t} vs {t_fail}");
                assert_eq!(msg, "disk full");
            }
            e => panic!("{e:?}"),
        }
        assert_eq!(
            s.sink_error.map(|e| e.to_string()).as_deref(),
            Some("disk full")
        );
        // the class of the error is I/O, not a failed simulation
        let e = powerbond::Error::from(s.result.error.unwrap());
        assert_eq!(e.class(), powerbond::Class::Io);
    }
}

/// Cancels the run once it has seen `after` rows.
struct Canceller {
    flag: std::sync::Arc<std::sync::atomic::AtomicBool>,
    after: usize,
    rows: Vec<(f64, f64)>,
}

impl RowSink for Canceller {
    fn row(&mut self, t: f64, _: &[f64], outputs: &[f64]) -> std::io::Result<()> {
        self.rows.push((t, outputs[0]));
        if self.rows.len() == self.after {
            self.flag.store(true, std::sync::atomic::Ordering::SeqCst);
        }
        Ok(())
    }
}

#[test]
fn an_interrupted_stream_keeps_its_rows() {
    let sys = rc(false);
    let mut o = opts(Method::Bdf, 5.0, 0.001);
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    o.cancel = Some(flag.clone());
    let mut sink = Canceller {
        flag,
        after: 1000,
        rows: Vec::new(),
    };
    let s = sim::simulate_streaming(&sys, sys.x0(), &o, None, &mut sink);
    assert!(
        matches!(s.result.error, Some(SolveError::Interrupted { .. })),
        "{:?}",
        s.result.error
    );
    assert!(s.rows >= 1000 && s.rows < 5001, "{}", s.rows);
    // the rows kept are the closed form q0 exp(-t / (R C)), R = C = q0 = 1
    for (t, q) in &sink.rows {
        assert!((q - (-t).exp()).abs() < 1e-6, "q({t}) = {q}");
    }
}
