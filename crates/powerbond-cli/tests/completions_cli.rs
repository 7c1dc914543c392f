//! `powerbond completions` and `powerbond man`: generated from the CLI definition, they
//! know every subcommand `powerbond help` lists.

mod common;
use common::{run, stdout_of};

/// The subcommands as `powerbond --help` lists them (the "Commands:" section).
fn subcommands() -> Vec<String> {
    let help = stdout_of(&["--help"]);
    let mut in_commands = false;
    let mut v = Vec::new();
    for l in help.lines() {
        if l.starts_with("Commands:") {
            in_commands = true;
            continue;
        }
        if in_commands {
            if !l.starts_with("  ") {
                break;
            }
            // Subcommand names start at the indentation; wrapped help lines are indented
            // further.
            if l.starts_with("   ") {
                continue;
            }
            if let Some(name) = l.split_whitespace().next() {
                if name != "help" {
                    v.push(name.to_string());
                }
            }
        }
    }
    // The parse found the commands this version is known to have.
    for known in [
        "check",
        "causality",
        "equations",
        "simulate",
        "run",
        "shaker",
        "components",
        "linearize",
        "bode",
        "metrics",
        "diagram",
        "completions",
        "man",
    ] {
        assert!(v.iter().any(|x| x == known), "{known} not in {v:?}");
    }
    v
}

#[test]
fn bash_completion_mentions_every_subcommand() {
    let script = stdout_of(&["completions", "bash"]);
    assert!(
        script.contains("complete -F _powerbond"),
        "registers a function"
    );
    for c in subcommands() {
        assert!(
            script.contains(&format!("powerbond__{}", c.replace('-', "__")))
                || script.contains(&format!("powerbond,{c})")),
            "bash completion lacks {c}"
        );
        // The word list offered after `powerbond ` names it.
        assert!(
            script.split_whitespace().any(|w| w == c),
            "bash completion never offers {c}"
        );
    }
    // Options of a subcommand are completed too.
    assert!(script.contains("--level") && script.contains("--t-end"));
}

#[test]
fn every_shell_gets_a_script() {
    let zsh = stdout_of(&["completions", "zsh"]);
    assert!(zsh.starts_with("#compdef powerbond"), "{}", &zsh[..40]);
    let fish = stdout_of(&["completions", "fish"]);
    assert!(fish.contains("complete -c powerbond"));
    let ps = stdout_of(&["completions", "powershell"]);
    assert!(ps.contains("Register-ArgumentCompleter"));
    let elvish = stdout_of(&["completions", "elvish"]);
    assert!(elvish.contains("edit:completion:arg-completer[powerbond]"));
    for c in subcommands() {
        assert!(zsh.contains(&format!("'{c}:")), "zsh lacks {c}");
        assert!(fish.contains(&format!("-a \"{c}\"")), "fish lacks {c}");
    }
    let o = run(&["completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2), "unknown shell is a usage error");
}

#[test]
fn man_page_has_name_synopsis_and_every_subcommand() {
    let man = stdout_of(&["man"]);
    assert!(man.contains(".TH powerbond 1"), "title header");
    for section in [
        ".SH NAME",
        ".SH SYNOPSIS",
        ".SH DESCRIPTION",
        ".SH SUBCOMMANDS",
    ] {
        assert!(man.contains(section), "{section} missing");
    }
    assert!(
        man.contains("powerbond \\- Bond\\-graph modelling"),
        "NAME line"
    );
    for c in subcommands() {
        assert!(
            man.contains(&format!("powerbond\\-{c}(1)")),
            "man page lacks subcommand {c}"
        );
    }
}

#[test]
fn man_out_writes_one_page_per_subcommand() {
    let dir = std::env::temp_dir().join(format!("pb-man-{}", std::process::id()));
    let o = run(&["man", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("powerbond.1").is_file());
    for c in subcommands() {
        let page = dir.join(format!("powerbond-{c}.1"));
        let text =
            std::fs::read_to_string(&page).unwrap_or_else(|e| panic!("{}: {e}", page.display()));
        assert!(
            text.contains(".SH NAME") && text.contains(".SH SYNOPSIS"),
            "{c}"
        );
    }
    // The simulate page documents its options.
    let sim = std::fs::read_to_string(dir.join("powerbond-simulate.1")).unwrap();
    assert!(sim.contains("\\-\\-t\\-end"), "simulate options");
    let _ = std::fs::remove_dir_all(&dir);
}
