//! Tests of reading experiment files.

use super::*;
use crate::graph::Atol;
use crate::model::ModelError;

fn with_plot(kind: &str, plot: &str) -> Result<Experiment, ModelError> {
    let freq = if kind == "frequency" {
        "\n[frequency]\ninput = \"u\"\noutput = \"y\"\n"
    } else {
        ""
    };
    let text = format!(
        "[experiment]\nname = \"e\"\nmodel = \"m.toml\"\nkind = \"{kind}\"\n{freq}\n[plot]\n{plot}\n"
    );
    read_experiment_str("e.toml", &text)
}

#[test]
fn plot_kinds_default_by_experiment_and_are_checked() {
    // a frequency experiment with markers only is a Bode plot
    let ex = with_plot("frequency", "markers = { f1 = 10.0 }").unwrap();
    assert_eq!(ex.plot.kind, None);
    assert_eq!(ex.plot.markers, [(10.0, "f1".to_string())]);
    // a time experiment: tracking when a response is named, else signals or time
    let ex = with_plot("time", "position = \"x\"\nreference = \"r\"").unwrap();
    assert_eq!(ex.plot.kind_or_default(), PlotKind::Tracking);
    assert_eq!(ex.plot.response.as_deref(), Some("x"));
    let ex = with_plot(
        "time",
        "panels = [[\"a\"], { label = \"L\", columns = [\"b\", \"c\"] }]",
    )
    .unwrap();
    assert_eq!(ex.plot.kind_or_default(), PlotKind::Signals);
    assert_eq!(ex.plot.panels[1].label.as_deref(), Some("L"));
    assert_eq!(ex.plot.panels[1].columns, ["b", "c"]);
    assert_eq!(
        with_plot("time", "").unwrap().plot.kind_or_default(),
        PlotKind::Time
    );
    // misfits
    for (kind, plot, msg) in [
        ("time", "markers = { f1 = 10.0 }", "markers belong"),
        ("frequency", "kind = \"time\"", "for time experiments"),
        ("frequency", "panels = [[\"a\"]]", "panels belong"),
        ("time", "response = \"x\"\nposition = \"y\"", "twice"),
        ("time", "error = 1", "true or false"),
    ] {
        let e = with_plot(kind, plot).unwrap_err();
        assert!(e.to_string().contains(msg), "{plot}: {e}");
        assert!(e.loc.line > 0, "{plot}: {e}");
    }
}

fn with_atol(line: &str) -> Result<Experiment, ModelError> {
    let text = format!(
        "[experiment]\nname = \"e\"\nmodel = \"m.toml\"\nkind = \"time\"\n\n[simulation]\n{line}\n"
    );
    read_experiment_str("e.toml", &text)
}

#[test]
fn atol_is_a_value_or_nominal() {
    assert_eq!(
        with_atol("atol = 1e-9").unwrap().atol,
        Some(Atol::Value(1e-9))
    );
    assert_eq!(
        with_atol("atol = \"nominal\"").unwrap().atol,
        Some(Atol::Nominal)
    );
    for bad in ["atol = 0", "atol = \"tight\"", "atol = -1.0"] {
        let e = with_atol(bad).expect_err(bad);
        assert!(e.to_string().contains("atol"), "{bad}: {e}");
        assert_eq!(e.loc.line, 7, "{bad}: {e}");
    }
}
