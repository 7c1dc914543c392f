//! Building a model under a wall-clock deadline (issue #20 item 6: `--wall-clock-limit`
//! counts loading): [`powerbond::model::build_within`] stops between its stages and
//! while components are expanded with the wall-clock error (class `Failed`), and a
//! deadline not reached builds the same model as [`powerbond::model::build`].

use powerbond::compile::{CompileError, Deadline};
use powerbond::model::{build, build_within, read_model_str};
use powerbond::{Class, Error};
use std::time::{Duration, Instant};

/// `n` valves of the component library on one supply, each into a tank.
fn components(n: usize) -> String {
    let mut s =
        String::from("[model]\nname = \"many\"\n[components]\nfluid = { type = \"fluid\" }\n");
    for k in 0..n {
        s += &format!("o{k} = {{ type = \"orifice\", Cd = 0.6, A = \"1 mm^2\" }}\n");
    }
    s += "[elements]\nP = { type = \"Se\", effort = \"10 bar\" }\nJ = { type = \"0\" }\n";
    for k in 0..n {
        s += &format!("T{k} = {{ type = \"C\", C = \"1e-12 m^3/Pa\", q0 = \"0\" }}\n");
    }
    s += "[bonds]\np = \"P -> J\"\n";
    for k in 0..n {
        s += &format!("a{k} = \"J -> o{k}.a\"\nb{k} = \"o{k}.b -> T{k}\"\n");
    }
    s
}

#[test]
fn a_used_up_deadline_stops_the_build_and_a_distant_one_changes_nothing() {
    let spec = read_model_str("many.toml", &components(300)).unwrap();
    let past = Deadline {
        start: Instant::now() - Duration::from_millis(10),
        limit: Duration::from_millis(1),
    };
    let Err(e) = build_within(&spec, Some(&past)) else {
        panic!("built past its deadline")
    };
    assert_eq!(e.class(), Class::Failed);
    let msg = e.to_string();
    assert!(
        matches!(&e, Error::Compile { error, .. } if matches!(**error, CompileError::WallClockLimit { .. })),
        "{msg}"
    );
    assert!(
        msg.starts_with(
            "many.toml: the wall-clock limit of 0.001 s was used up before the simulation started"
        ) && msg.contains("(stopped while building the model: expanding the components)"),
        "{msg}"
    );
    let far = Deadline::from_now(Duration::from_secs(3600));
    let a = build_within(&spec, Some(&far)).unwrap();
    let b = build(&spec).unwrap();
    assert_eq!(a.elements.len(), b.elements.len());
    assert_eq!(a.bonds.len(), b.bonds.len());
    assert!(a.elements.len() > 600, "{}", a.elements.len());
    // a model error stays a model error (bad input) under a deadline
    let bad = read_model_str(
        "bad.toml",
        "[model]\nname = \"x\"\n[elements]\nC1 = { type = \"C\", C = -1 }\n[bonds]\n",
    )
    .unwrap();
    let e = build_within(&bad, Some(&far)).unwrap_err();
    assert_eq!(e.class(), Class::BadInput, "{e}");
}
