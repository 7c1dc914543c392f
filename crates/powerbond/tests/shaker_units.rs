//! Every output of the shaker's step scenario has a unit, none is `Unknown`: the
//! physical ones come from the components' laws and their parameters' declared units
//! (also where a component's default is a bare number), the normalised ones (spool
//! position `x_v`, command `u`, both in [-1, 1] in Arvani et al. 2011) are
//! dimensionless. Checked against the quantities by hand, not by the columns' names.

use powerbond::compile::{compile, CompileOptions};
use powerbond::sim::Unit;

#[test]
fn every_output_of_the_step_scenario_has_a_known_unit() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let model = powerbond::model::load(&root.join("examples/shaker/models/simplified.toml"))
        .expect("the simplified shaker");
    let sys = compile(&model, &CompileOptions::default()).expect("compile");
    let want = [
        ("r", "m"),
        ("x", "m"),
        ("v", "m/s"),
        ("p_A", "Pa"),
        ("p_B", "Pa"),
        ("x_v", ""),
        ("u", ""),
        ("i_coil", "A"),
        ("q_A", "m^3/s"),
        ("q_B", "m^3/s"),
        ("q_rvA", "m^3/s"),
        ("q_rvB", "m^3/s"),
    ];
    let mut bad = Vec::new();
    for (name, unit) in sys.output_names().iter().zip(sys.output_units()) {
        if *unit == Unit::Unknown {
            bad.push(format!("{name}: unknown"));
        }
        if let Some((_, w)) = want.iter().find(|(n, _)| n == name) {
            if unit.symbol() != *w {
                bad.push(format!("{name}: {:?}, expected '{w}'", unit));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
