//! The state nominals an FMU declares (docs/fmi.md "Model exchange"): importers such as
//! FMPy set each state's absolute tolerance to `rtol * nominal`, so at the model's own
//! `[simulation]` rtol that must be no looser than what `powerbond simulate` uses: the
//! model's `atol` value (or, with `atol = "nominal"`, rtol times the state's magnitude).
//! Checked on every example model, for FMI 3.0 and 2.0: the `nominal` attributes of the
//! states in modelDescription.xml, the wrapper's table behind
//! `fmi3GetNominalsOfContinuousStates` / `fmi2GetNominalsOfContinuousStates`, and the rule
//! against the model's tolerances and the states' magnitudes (`System::nominals`).

use powerbond::compile::{compile, CompileOptions};
use powerbond::export::fmu::{fmu_files, FmiVersion, FmuOptions};
use powerbond::graph::Atol;
use std::path::{Path, PathBuf};

fn models() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut v = Vec::new();
    for dir in [
        "examples/verification",
        "examples/components",
        "examples/shaker/models",
    ] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                v.push(p);
            }
        }
    }
    v.sort();
    v
}

/// The `nominal` attribute of each state variable (description "state"), in order.
fn declared(xml: &str) -> Vec<f64> {
    let mut out = Vec::new();
    let mut in_state = false;
    for l in xml.lines() {
        if l.contains("description=\"state\"") {
            in_state = true;
        }
        if in_state {
            if let Some(i) = l.find(" nominal=\"") {
                let rest = &l[i + 10..];
                out.push(rest[..rest.find('"').unwrap()].parse().unwrap());
                in_state = false;
            } else if l.contains("/>") && !l.contains("<ScalarVariable") {
                in_state = false;
            }
        }
    }
    out
}

/// The wrapper's `nominals[NX] = {...}` table.
fn table(wrapper: &str) -> Vec<f64> {
    let l = wrapper
        .lines()
        .find(|l| l.starts_with("static const double nominals[NX]"))
        .unwrap();
    let body = &l[l.find('{').unwrap() + 1..l.find('}').unwrap()];
    body.split(',').map(|s| s.trim().parse().unwrap()).collect()
}

#[test]
fn state_nominals_give_importers_the_models_absolute_tolerances() {
    let mut checked = 0;
    let mut tightened = 0;
    for m in models() {
        let model = powerbond::model::load(&m).unwrap();
        let sys = compile(&model, &CompileOptions::default()).unwrap();
        let n = sys.x0().len();
        let magnitude = sys.nominals();
        let rtol = model.sim.rtol;
        for fmi in [FmiVersion::V3, FmiVersion::V2] {
            let opts = FmuOptions {
                fmi,
                sources_only: true,
                ..FmuOptions::default()
            };
            let f = fmu_files(&model, &sys, &opts).unwrap();
            let xml_nom = declared(&f.description);
            assert_eq!(xml_nom.len(), n, "{}: a nominal per state", m.display());
            if n > 0 {
                assert_eq!(table(&f.wrapper), xml_nom, "{}: XML and C", m.display());
            }
            for (i, (&v, &mag)) in xml_nom.iter().zip(&magnitude).enumerate() {
                assert!(v > 0.0 && v.is_finite(), "{}: state {i}", m.display());
                assert!(
                    v <= mag,
                    "{}: state {i}: {v} above magnitude {mag}",
                    m.display()
                );
                match model.sim.atol {
                    // FMPy's atol_i = rtol * nominal_i is at most the model's atol
                    Atol::Value(a) => {
                        assert!(
                            rtol * v <= a * (1.0 + 1e-12),
                            "{}: state {i}: rtol*nominal {} above atol {a}",
                            m.display(),
                            rtol * v
                        );
                        // and not tighter than needed: the magnitude, or exactly atol/rtol
                        assert!(
                            v == mag || (v - a / rtol).abs() <= 1e-12 * v,
                            "{}: state {i}: {v}",
                            m.display()
                        );
                        if v < mag {
                            tightened += 1;
                        }
                    }
                    Atol::Nominal => assert_eq!(v, mag, "{}: state {i}", m.display()),
                }
                checked += 1;
            }
        }
    }
    eprintln!("{checked} state nominals checked, {tightened} set by atol/rtol below the magnitude");
    assert!(checked > 100 && tightened > 0);
}
