//! The submodels found in library folders: what `powerbond components` lists beside the
//! built-in components, and the interface (ports, parameters, signals) of one of them.

use super::submodel::search_path;
use crate::spec::{ModelError, ModelSpec, Value};
use std::path::{Path, PathBuf};

/// A submodel file found in a library folder.
#[derive(Clone, Debug, PartialEq)]
pub struct SubmodelEntry {
    /// Type name (the file name without `.toml`).
    pub name: String,
    /// The file.
    pub path: PathBuf,
    /// Its `[model] description` (empty when the file cannot be read: `describe` says why).
    pub description: String,
}

/// The submodels (`NAME.toml` files declaring `[ports]`, `[inputs]` or `[outputs]`) in
/// `folders`, in folder order, then by name; a name found in an earlier folder hides the
/// same name later (as when a type is looked up). Unreadable folders are skipped.
pub fn submodels_in(folders: &[PathBuf]) -> Vec<SubmodelEntry> {
    let mut out: Vec<SubmodelEntry> = Vec::new();
    for d in folders {
        let Ok(rd) = std::fs::read_dir(d) else {
            continue;
        };
        let mut found: Vec<SubmodelEntry> = rd
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml") && p.is_file())
            .filter_map(|p| {
                let name = p.file_stem()?.to_str()?.to_string();
                let spec = read_interface(&p).ok()?;
                let iface = &spec.interface;
                (!iface.ports.is_empty() || !iface.inputs.is_empty()).then(|| SubmodelEntry {
                    name,
                    description: spec.description.clone(),
                    path: p,
                })
            })
            .collect();
        found.sort_by(|a, b| a.name.cmp(&b.name));
        for f in found {
            if !out.iter().any(|o| o.name == f.name) {
                out.push(f);
            }
        }
    }
    out
}

/// The submodels on the search path (`POWERBOND_PATH`).
pub fn submodels_on_path() -> Vec<SubmodelEntry> {
    submodels_in(&search_path())
}

/// The lines `powerbond components` shows after the built-in components
/// ([`crate::components::listing`]): the submodels on the search path, one per line
/// (name, `submodel`, description and file); empty when there are none.
pub fn submodels_listing() -> String {
    let subs = submodels_on_path();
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

/// The submodel file `name` stands for: a path to a model file (it ends in `.toml` or
/// has a `/`: `lib/valve.toml`), or the name of one on the search path; `None` when it is
/// neither (a built-in component type, or nothing).
pub fn find_submodel(name: &str) -> Option<PathBuf> {
    if name.ends_with(".toml") || name.contains('/') {
        return Some(PathBuf::from(name));
    }
    submodels_on_path()
        .into_iter()
        .find(|e| e.name == name)
        .map(|e| e.path)
}

/// Read one file's own sections (without reading the submodels it uses).
fn read_interface(path: &Path) -> Result<ModelSpec, ModelError> {
    let file = path.display().to_string();
    let bytes = super::read_input_file(path, "cannot read the file")?;
    let text = super::text_of(&file, &bytes)?;
    super::toml::parse_model_str(&file, text)
}

fn text(v: &Value) -> String {
    match v {
        Value::Number(x) => format!("{x}"),
        Value::Text(s) => s.clone(),
        Value::Bool(b) => b.to_string(),
        Value::List(_) => "(list)".into(),
    }
}

/// The interface of a submodel file as text: its description, ports (name, domain, inner
/// end), parameters (name, unit, default, range, description), signal inputs and outputs.
pub fn describe(path: &Path) -> Result<String, ModelError> {
    let spec = read_interface(path)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let mut s = format!("{name} (submodel, {})", path.display());
    if !spec.description.is_empty() {
        s.push_str(&format!(": {}", spec.description));
    }
    s.push('\n');
    let i = &spec.interface;
    if !i.ports.is_empty() {
        s.push_str("\nports:\n");
        for p in &i.ports {
            s.push_str(&format!(
                "  {:10} {:12} at {:10} {}\n",
                p.name,
                p.domain.name(),
                p.at,
                p.description
            ));
        }
    }
    let own: Vec<_> = spec
        .params
        .iter()
        .filter(|p| p.component.is_none())
        .collect();
    if !own.is_empty() {
        s.push_str("\nparameters (name, unit, default, range, description):\n");
        let w = own.iter().map(|p| p.name.len()).max().unwrap_or(4);
        for p in own {
            let d = i.params.iter().find(|d| d.name == p.name);
            let unit = d.and_then(|d| d.unit.clone()).unwrap_or_default();
            let range = match d.map(|d| (d.min, d.max)) {
                Some((Some(a), Some(b))) => format!("[{a}, {b}]"),
                Some((Some(a), None)) => format!(">= {a}"),
                Some((None, Some(b))) => format!("<= {b}"),
                _ => String::new(),
            };
            s.push_str(&format!(
                "  {:w$}  {:10} {:18} {:12} {}\n",
                p.name,
                unit,
                text(&p.value.value),
                range,
                p.description
            ));
        }
    }
    if !i.inputs.is_empty() {
        s.push_str("\nsignal inputs (name, unit, default, description):\n");
        for x in &i.inputs {
            s.push_str(&format!(
                "  {:10} {:8} {:12} {}\n",
                x.name,
                x.unit,
                x.default
                    .as_ref()
                    .map(|d| text(&d.value))
                    .unwrap_or_else(|| "(required)".into()),
                x.description
            ));
        }
    }
    if !spec.outputs.is_empty() {
        s.push_str("\nsignal outputs (name = expression):\n");
        for o in &spec.outputs {
            s.push_str(&format!("  {:10} = {}\n", o.name, text(&o.value.value)));
        }
    }
    s.push_str(&format!(
        "\nuse: NAME = {{ type = \"{name}\", PARAM = VALUE, ... }} in [components], with its folder in [model] uses or POWERBOND_PATH, or type = \"path/to/{name}.toml\"\n"
    ));
    Ok(s)
}

/// The hierarchy of submodel instances of a model as read, one line each, indented by
/// depth (`axis (lib/axis.toml)`, `  axis.valve (lib/prop_valve.toml)`); empty when the
/// model has none.
pub fn hierarchy_text(spec: &ModelSpec) -> String {
    let mut s = String::new();
    for i in &spec.instances {
        let depth = i.name.matches('.').count();
        s.push_str(&format!(
            "{}{} = {} ({})\n",
            "  ".repeat(depth),
            i.name,
            i.type_name,
            i.file
        ));
    }
    s
}
