//! `powerbond diagram`: the arguments; the drawing is the library's
//! [`powerbond::diagram`] (model → SVG or Graphviz DOT text).

use crate::{compile_model, failure, Failure};
use powerbond::diagram as d;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `powerbond diagram`.
#[derive(clap::Args)]
pub struct DiagramArgs {
    /// Model file (TOML).
    file: PathBuf,
    /// File to write (default: standard output).
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Output format, svg or dot; default: from the extension of --out (.dot or .gv:
    /// dot), else svg.
    #[arg(long)]
    format: Option<d::Format>,
    /// flat (every element and junction) or components (one node per component
    /// instance).
    #[arg(long, default_value = "flat")]
    level: d::Level,
    /// With --level components: open this component or submodel instance (its elements
    /// drawn one by one, its inner instances one node each); repeatable
    /// (`--expand axis --expand axis.valve`).
    #[arg(long, value_name = "NAME")]
    expand: Vec<String>,
    /// Direction of the layers (the power flow) in the drawing: lr or tb.
    #[arg(long, default_value = "lr")]
    direction: d::Direction,
    /// Override a parameter: NAME=VALUE (the drawing itself does not depend on values,
    /// but causality can: a parameter switches a law).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

/// `powerbond diagram`.
pub fn diagram(a: DiagramArgs) -> Result<(), Failure> {
    if let Some(out) = &a.out {
        crate::output::refuse_input(out, &[&a.file], "--out")?;
    }
    let mut spec = powerbond::model::read_model_file(&a.file).map_err(failure)?;
    for s in &a.set {
        let (name, value) = crate::parse_set(s)?;
        spec.set(&name, &value);
    }
    let model = powerbond::model::build(&spec).map_err(failure)?;
    let sys = compile_model(&model, false)?;
    let format = a.format.unwrap_or_else(|| match &a.out {
        Some(p) if has_ext(p, &["dot", "gv"]) => d::Format::Dot,
        _ => d::Format::Svg,
    });
    let text = d::diagram_expanded(
        &spec,
        &model,
        &sys.report,
        a.level,
        &a.expand,
        a.direction,
        format,
    )
    // A failed layout is an internal problem (exit 1), as before; a graph too large for
    // the SVG layout is bad input (exit 2).
    .map_err(|e| match e {
        d::DiagramError::TooLarge { .. } | d::DiagramError::UnknownInstance { .. } => {
            crate::bad_input(e)
        }
        e => Failure::from(anyhow::Error::from(e)),
    })?;
    match &a.out {
        Some(p) => crate::output::save(p, text.as_bytes())?,
        None => std::io::stdout().lock().write_all(text.as_bytes())?,
    }
    Ok(())
}

fn has_ext(p: &Path, exts: &[&str]) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| exts.iter().any(|x| e.eq_ignore_ascii_case(x)))
}
