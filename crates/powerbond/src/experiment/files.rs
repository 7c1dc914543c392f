//! Experiments from the file system: one experiment file, or every experiment file of a
//! folder. A folder of experiments holds experiments only (their models sit in a folder
//! of their own, e.g. `examples/shaker/models/` beside `examples/shaker/experiments/`); a
//! folder without `.toml` files but with an `experiments/` folder stands for that folder.
//! A model file where an experiment is expected is a clear error naming it.
//!
//! The shaker's experiments and models are also built in ([`shaker`]): `powerbond
//! shaker` runs them from any folder, and so can any other front-end.

use super::{read_experiment_str, EmbeddedSource, Experiment, FileSource, ModelSource};
use crate::graph::Loc;
use crate::model::{ErrorKind, ModelError};
use std::path::{Path, PathBuf};

/// An experiment with the source of its model.
pub type Scenario = (Experiment, Box<dyn ModelSource>);

fn read_error(path: &Path, what: &str, e: std::io::Error) -> ModelError {
    ModelError::new(
        ErrorKind::UnknownName,
        Loc {
            file: path.display().to_string(),
            line: 0,
            col: 0,
        },
        format!("{what}: {e}"),
    )
}

/// The `.toml` files of a folder, sorted by name.
fn toml_files(dir: &Path) -> Result<Vec<PathBuf>, ModelError> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| read_error(dir, "cannot read the folder", e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    Ok(v)
}

/// The experiments of `path`: an experiment file, or every `.toml` file of a folder (each
/// must be an experiment), or, for a folder without any, of its `experiments/` folder.
/// Each model is read relative to its experiment file.
pub fn from_path(path: &Path) -> Result<Vec<Scenario>, ModelError> {
    let files = if path.is_dir() {
        let mut files = toml_files(path)?;
        let sub = path.join("experiments");
        if files.is_empty() && sub.is_dir() {
            files = toml_files(&sub)?;
        }
        if files.is_empty() {
            return Err(ModelError::new(
                ErrorKind::Missing,
                Loc {
                    file: path.display().to_string(),
                    line: 0,
                    col: 0,
                },
                "no experiment files in this folder",
            ));
        }
        files
    } else {
        vec![path.to_path_buf()]
    };
    let mut list: Vec<Scenario> = Vec::new();
    for f in files {
        let bytes = crate::model::read_input_file(&f, "cannot read the file")?;
        let name = f.display().to_string();
        let text = crate::model::text_of(&name, &bytes)?;
        let ex = read_experiment_str(&name, text)?;
        let dir = f.parent().map(Path::to_path_buf).unwrap_or_default();
        list.push((ex, Box::new(FileSource { dir })));
    }
    Ok(list)
}

/// The shaker's models (Arvani et al. 2011, docs/shaker.md), embedded: (path relative to
/// `examples/shaker/`, text). The embedded experiments name them as `models/NAME.toml`.
pub static SHAKER_FILES: &[(&str, &str)] = &[
    (
        "models/simplified.toml",
        include_str!("../../../../examples/shaker/models/simplified.toml"),
    ),
    (
        "models/full_circuit.toml",
        include_str!("../../../../examples/shaker/models/full_circuit.toml"),
    ),
    (
        "models/valve_rig.toml",
        include_str!("../../../../examples/shaker/models/valve_rig.toml"),
    ),
];

/// The shaker's experiments, embedded (file name under `examples/shaker/experiments/`,
/// text), in run order: the valve's frequency and step responses, the actuator's step,
/// sine and relief runs, the full circuit, then the position loop's open and closed
/// frequency responses (docs/analysis.md).
pub static SHAKER_EXPERIMENTS: &[(&str, &str)] = &[
    (
        "valve-bode.toml",
        include_str!("../../../../examples/shaker/experiments/valve-bode.toml"),
    ),
    (
        "valve-step.toml",
        include_str!("../../../../examples/shaker/experiments/valve-step.toml"),
    ),
    (
        "step.toml",
        include_str!("../../../../examples/shaker/experiments/step.toml"),
    ),
    (
        "sine.toml",
        include_str!("../../../../examples/shaker/experiments/sine.toml"),
    ),
    (
        "relief.toml",
        include_str!("../../../../examples/shaker/experiments/relief.toml"),
    ),
    (
        "full-circuit.toml",
        include_str!("../../../../examples/shaker/experiments/full-circuit.toml"),
    ),
    (
        "position-loop-open.toml",
        include_str!("../../../../examples/shaker/experiments/position-loop-open.toml"),
    ),
    (
        "position-loop-closed.toml",
        include_str!("../../../../examples/shaker/experiments/position-loop-closed.toml"),
    ),
];

/// The names of the embedded shaker scenarios, in run order: the file stems, which are
/// the experiments' names (a test checks they agree). Cheap: nothing is parsed (the
/// CLI's help text is built from them on every invocation).
pub fn shaker_names() -> Vec<String> {
    SHAKER_EXPERIMENTS
        .iter()
        .map(|(file, _)| file.trim_end_matches(".toml").to_string())
        .collect()
}

/// The embedded shaker experiments with their embedded models, all or those named in
/// `only` (each must be one of [`shaker_names`]: an error names it and the scenarios).
pub fn shaker(only: &[String]) -> Result<Vec<Scenario>, String> {
    let mut list = Vec::new();
    for (name, text) in SHAKER_EXPERIMENTS {
        let ex = read_experiment_str(&format!("(embedded) experiments/{name}"), text)
            .map_err(|e| e.to_string())?;
        if only.is_empty() || only.contains(&ex.name) {
            let src: Box<dyn ModelSource> = Box::new(EmbeddedSource {
                files: SHAKER_FILES,
            });
            list.push((ex, src));
        }
    }
    if let Some(bad) = only
        .iter()
        .find(|n| !list.iter().any(|(e, _)| &e.name == *n))
    {
        return Err(format!(
            "--only {bad}: no such shaker scenario (scenarios: {})",
            shaker_names().join(", ")
        ));
    }
    Ok(list)
}

/// The parameter overrides `set` (NAME, VALUE) of a batch of scenarios (`powerbond run
/// FOLDER --set`), per scenario: an override applies to the scenarios whose model has
/// that parameter (`params[i]`: the parameter names of scenario i's model, from
/// [`super::prepare`]); one that no scenario has is a mistake, an error naming
/// it and the first scenario's first parameters.
pub fn overrides_per_scenario(
    params: &[Vec<String>],
    set: &[(String, String)],
) -> Result<Vec<Vec<(String, String)>>, String> {
    if let Some((k, _)) = set
        .iter()
        .find(|(k, _)| !params.iter().any(|n| n.contains(k)))
    {
        return Err(format!(
            "--set {k}: unknown parameter '{k}' (no scenario's model has it; e.g. {})",
            params
                .first()
                .map(|n| n.iter().take(12).cloned().collect::<Vec<_>>().join(", "))
                .unwrap_or_default()
        ));
    }
    Ok(params
        .iter()
        .map(|names| {
            set.iter()
                .filter(|(k, _)| names.contains(k))
                .cloned()
                .collect()
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_shaker_is_the_example_folder() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaker");
        for (f, text) in SHAKER_FILES {
            let on_disk = std::fs::read_to_string(root.join(f)).expect("an example model");
            assert_eq!(*text, on_disk, "{f}");
        }
        // every experiment of the folder is built in, under its own name
        let dir = root.join("experiments");
        let on_disk = toml_files(&dir).expect("the experiments folder");
        assert_eq!(on_disk.len(), SHAKER_EXPERIMENTS.len());
        let all = shaker(&[]).expect("the embedded scenarios");
        assert_eq!(all.len(), SHAKER_EXPERIMENTS.len());
        for ((ex, _), name) in all.iter().zip(shaker_names()) {
            assert_eq!(ex.name, name);
            let text = std::fs::read_to_string(dir.join(format!("{name}.toml"))).unwrap();
            assert!(SHAKER_EXPERIMENTS.contains(&(&format!("{name}.toml")[..], &text[..])));
        }
    }

    #[test]
    fn an_override_goes_to_the_scenarios_that_have_it() {
        let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let params = [names(&["m", "k"]), names(&["k", "R"])];
        let set = |v: &[&str]| {
            v.iter()
                .map(|k| (k.to_string(), "1".to_string()))
                .collect::<Vec<_>>()
        };
        let per = overrides_per_scenario(&params, &set(&["k", "R"])).unwrap();
        assert_eq!(per, [set(&["k"]), set(&["k", "R"])]);
        assert_eq!(
            overrides_per_scenario(&params, &[]).unwrap(),
            [set(&[]), set(&[])]
        );
        let e = overrides_per_scenario(&params, &set(&["k", "L"])).unwrap_err();
        assert_eq!(
            e,
            "--set L: unknown parameter 'L' (no scenario's model has it; e.g. m, k)"
        );
    }

    #[test]
    fn only_picks_scenarios_by_name() {
        let two = shaker(&["step".into(), "relief".into()]).expect("two scenarios");
        let names: Vec<&str> = two.iter().map(|(e, _)| e.name.as_str()).collect();
        assert_eq!(names, ["step", "relief"], "in run order");
        let e = shaker(&["stepp".into()]).err().expect("an unknown name");
        assert!(
            e.starts_with("--only stepp: no such shaker scenario (scenarios: valve-bode,"),
            "{e}"
        );
    }
}
