//! `powerbond components`: the listing and the per-component help come from the registry.

mod common;
use common::run;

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

/// docs/components.md is generated from the registry; it must match what the registry
/// says now.
#[test]
fn docs_components_md_is_up_to_date() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/components.md");
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    let o = run(&["components", "--markdown"]);
    assert!(o.status.success());
    let generated = String::from_utf8(o.stdout).unwrap();
    assert_eq!(generated, powerbond::components::catalogue_markdown());
    assert!(
        committed == generated,
        "docs/components.md is out of date with the component registry; regenerate it with\n  \
         cargo run --release -p powerbond-cli -- components --markdown > docs/components.md"
    );
}

#[test]
fn markdown_catalogue_documents_every_component_and_parameter() {
    let md = powerbond::components::catalogue_markdown();
    for c in powerbond::components::registry() {
        assert!(
            md.contains(&format!("\n## {}\n", c.type_name)),
            "{}",
            c.type_name
        );
        assert!(md.contains(&format!("| [`{0}`](#{0}) |", c.type_name)));
        for p in c.params {
            let row = format!(
                "| `{}` | {} |",
                p.name,
                if p.unit.is_empty() { "1" } else { p.unit }
            );
            assert!(md.contains(&row), "{}: {row}", c.type_name);
        }
        for p in c.ports {
            assert!(md.contains(&format!("| `{}` | {} |", p.name, p.domain.name())));
        }
    }
}
