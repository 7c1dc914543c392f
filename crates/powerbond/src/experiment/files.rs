//! Experiments from the file system: one experiment file, or every experiment file of a
//! folder. A folder of experiments holds experiments only (their models sit in a folder
//! of their own, e.g. `examples/shaker/models/` beside `examples/shaker/experiments/`); a
//! folder without `.toml` files but with an `experiments/` folder stands for that folder.
//! A model file where an experiment is expected is a clear error naming it.

use super::{read_experiment_str, Experiment, FileSource, ModelSource};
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
