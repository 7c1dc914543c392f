//! A component described as text for a terminal: the one-line-per-component listing
//! ([`listing`], `powerbond components`) and the full help of one ([`describe`],
//! `powerbond components NAME`): summary, documentation with the equations, ports,
//! parameters (unit, default, description), signal inputs and outputs. Every front-end
//! shows the same text; [`super::catalogue_markdown`] is the Markdown form.

use super::{find, registry, ComponentDef};

/// One line per component of the [`registry`] (type name, category, summary), then a
/// line on how to see one.
pub fn listing() -> String {
    let reg = registry();
    let w = reg.iter().map(|c| c.type_name.len()).max().unwrap_or(8);
    let mut s = String::new();
    for c in reg {
        s.push_str(&format!(
            "{:w$}  {:10}  {}\n",
            c.type_name, c.category, c.summary
        ));
    }
    s.push_str("\n`powerbond components NAME` shows the ports, parameters and equations.\n");
    s
}

/// The full help of a component: `TYPE (CATEGORY): SUMMARY`, its documentation, then its
/// ports (name, domain, description), parameters (name, unit, default or `(required)`,
/// description), signal inputs and outputs (name, unit, description) and whether it uses
/// a fluid.
pub fn describe(c: &ComponentDef) -> String {
    let mut s = format!(
        "{} ({}): {}\n\n{}\n",
        c.type_name, c.category, c.summary, c.doc
    );
    if !c.ports.is_empty() {
        s.push_str("\nports:\n");
        for p in c.ports {
            s.push_str(&format!(
                "  {:10} {:12} {}\n",
                p.name,
                p.domain.name(),
                p.description
            ));
        }
    }
    if !c.params.is_empty() {
        s.push_str("\nparameters (name, unit, default, description):\n");
        let w = c.params.iter().map(|p| p.name.len()).max().unwrap_or(4);
        for p in c.params {
            s.push_str(&format!(
                "  {:w$}  {:14} {:24} {}\n",
                p.name,
                p.unit,
                p.default.unwrap_or("(required)"),
                p.description
            ));
        }
    }
    for (title, list) in [("signal inputs", c.inputs), ("signal outputs", c.outputs)] {
        if !list.is_empty() {
            s.push_str(&format!("\n{title}:\n"));
            for i in list {
                s.push_str(&format!("  {:10} {:8} {}\n", i.name, i.unit, i.description));
            }
        }
    }
    if c.uses_fluid {
        s.push_str(
            "\nuses the fluid named by its field `fluid` (default: the instance `fluid`).\n",
        );
    }
    s
}

/// [`describe`] of the component type `name`, or an error naming the known types.
pub fn describe_named(name: &str) -> Result<String, String> {
    match find(name) {
        Some(c) => Ok(describe(c)),
        None => {
            let known: Vec<&str> = registry().iter().map(|c| c.type_name).collect();
            Err(format!(
                "unknown component '{name}' (known: {})",
                known.join(", ")
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_component_is_listed_once() {
        let l = listing();
        for c in registry() {
            let lines = l
                .lines()
                .filter(|x| x.split_whitespace().next() == Some(c.type_name))
                .count();
            assert_eq!(lines, 1, "{} in\n{l}", c.type_name);
        }
        assert!(l.ends_with("shows the ports, parameters and equations.\n"));
    }

    #[test]
    fn a_description_has_every_port_parameter_and_signal() {
        for c in registry() {
            let d = describe(c);
            assert!(d.starts_with(&format!("{} ({}): ", c.type_name, c.category)));
            for p in c.ports {
                assert!(
                    d.lines()
                        .any(|l| l.split_whitespace().next() == Some(p.name)
                            && l.contains(p.domain.name())),
                    "{}: port {} in\n{d}",
                    c.type_name,
                    p.name
                );
            }
            for p in c.params {
                let default = p.default.unwrap_or("(required)");
                assert!(
                    d.lines()
                        .any(|l| l.split_whitespace().next() == Some(p.name)
                            && l.contains(default)
                            && l.contains(p.unit)),
                    "{}: parameter {} in\n{d}",
                    c.type_name,
                    p.name
                );
            }
            for i in c.inputs.iter().chain(c.outputs) {
                assert!(
                    d.lines()
                        .any(|l| l.split_whitespace().next() == Some(i.name)),
                    "{}: signal {} in\n{d}",
                    c.type_name,
                    i.name
                );
            }
            assert_eq!(
                d.contains("uses the fluid"),
                c.uses_fluid,
                "{}",
                c.type_name
            );
        }
    }

    #[test]
    fn an_unknown_name_lists_the_known_ones() {
        let e = describe_named("no_such_part").unwrap_err();
        assert!(
            e.starts_with("unknown component 'no_such_part' (known: "),
            "{e}"
        );
        for c in registry() {
            assert!(e.contains(c.type_name), "{e}");
        }
        assert_eq!(
            describe_named("servovalve"),
            Ok(describe(find("servovalve").unwrap()))
        );
    }
}
