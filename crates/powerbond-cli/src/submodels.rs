//! `powerbond components` for submodels (model files on `POWERBOND_PATH`) and the
//! hierarchy lines of `powerbond check`; the logic is the library's
//! [`powerbond::model::catalogue`].

use crate::{failure, Failure};
use powerbond::model::catalogue;
use std::path::Path;

/// The lines of `powerbond components` after the built-in components: the submodels
/// found on `POWERBOND_PATH` (nothing when it is unset or holds none).
pub fn listing() -> String {
    let subs = catalogue::submodels_on_path();
    if subs.is_empty() {
        return String::new();
    }
    let w = subs.iter().map(|s| s.name.len()).max().unwrap_or(8);
    let mut s = String::from("\nsubmodels on POWERBOND_PATH:\n");
    for e in subs {
        s.push_str(&format!(
            "{:w$}  {:10}  {}\n",
            e.name,
            "submodel",
            if e.description.is_empty() {
                e.path.display().to_string()
            } else {
                format!("{} ({})", e.description, e.path.display())
            }
        ));
    }
    s
}

/// `powerbond components NAME` for a submodel: a path to a model file (`lib/valve.toml`)
/// or the name of one on `POWERBOND_PATH`; `None` when NAME is neither (then it is looked
/// up among the built-in components).
pub fn help(name: &str) -> Option<Result<String, Failure>> {
    let path = if name.ends_with(".toml") || name.contains('/') {
        Path::new(name).to_path_buf()
    } else {
        catalogue::submodels_on_path()
            .into_iter()
            .find(|e| e.name == name)?
            .path
    };
    Some(catalogue::describe(&path).map_err(failure))
}

/// The hierarchy of submodel instances of a model file, for `powerbond check` (empty
/// when it has none).
pub fn hierarchy(file: &Path) -> String {
    match powerbond::model::read_model_file(file) {
        Ok(spec) if !spec.instances.is_empty() => {
            let mut s = String::from("  submodel instances:\n");
            for l in catalogue::hierarchy_text(&spec).lines() {
                s.push_str(&format!("    {l}\n"));
            }
            s
        }
        _ => String::new(),
    }
}
