//! `powerbond components`: the listing and the per-component help come from the registry.

use std::process::Command;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_powerbond"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn listing_names_every_registered_component() {
    let o = run(&["components"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for c in powerbond::components::registry() {
        assert!(
            text.lines()
                .any(|l| l.starts_with(c.type_name) && l.contains(c.summary)),
            "{} missing from\n{text}",
            c.type_name
        );
    }
}

#[test]
fn help_shows_ports_parameters_and_outputs() {
    for c in powerbond::components::registry() {
        let o = run(&["components", c.type_name]);
        assert!(o.status.success(), "{}", c.type_name);
        let text = String::from_utf8_lossy(&o.stdout);
        for p in c.ports {
            assert!(text.contains(p.name), "{}: port {}", c.type_name, p.name);
        }
        for p in c.params {
            assert!(
                text.lines()
                    .any(|l| l.trim_start().starts_with(p.name) && l.contains(p.unit)),
                "{}: parameter {} with unit {}",
                c.type_name,
                p.name,
                p.unit
            );
        }
        for s in c.outputs {
            assert!(text.contains(s.name), "{}: output {}", c.type_name, s.name);
        }
    }
}

#[test]
fn unknown_component_is_bad_input() {
    let o = run(&["components", "no_such_thing"]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("unknown component 'no_such_thing'") && e.contains("servovalve"),
        "{e}"
    );
}
