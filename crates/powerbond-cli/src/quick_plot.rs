//! `simulate --plot FILE` and `powerbond plot RESULT.csv`: a quick look at a result
//! without an experiment file (docs/plotting.md). The figures come from the
//! `powerbond-plot` crate; labels and units from the result.

use crate::{bad_input, Failure};
use anyhow::{anyhow, Context};
use powerbond_plot as plot;
use std::path::{Path, PathBuf};

/// Arguments of `powerbond plot`.
#[derive(clap::Args)]
pub struct PlotArgs {
    /// CSV written by `powerbond simulate` or `powerbond run` (header `time [s],x [m],...`,
    /// or the older `time,x,...`).
    pub file: PathBuf,
    /// Columns to draw, by name, comma-separated (default: every column); one panel per
    /// unit.
    #[arg(long, value_delimiter = ',', value_name = "NAME,...")]
    pub y: Vec<String>,
    /// Image to write: .png or .svg (default: the CSV's name with .png).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Figure title (default: the file name).
    #[arg(long)]
    pub title: Option<String>,
}

/// The image format of a path by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// PNG.
    Png,
    /// SVG.
    Svg,
}

/// The format of `path`, or exit 2 naming the extensions accepted.
pub fn image_format(path: &Path, flag: &str) -> Result<Format, Failure> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => Ok(Format::Png),
        Some("svg") => Ok(Format::Svg),
        other => Err(bad_input(anyhow!(
            "{flag} {}: cannot tell the image format from {} (use a .png or .svg file)",
            path.display(),
            match other {
                Some(e) => format!("the extension '.{e}'"),
                None => "a name without an extension".to_string(),
            }
        ))),
    }
}

/// Write `fig` to `path` in `format`.
pub fn write(fig: &plot::Figure, path: &Path, format: Format) -> Result<(), Failure> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    match format {
        Format::Png => crate::output::save_png(fig, path)?,
        Format::Svg => crate::output::save_svg(fig, path)?,
    }
    Ok(())
}

/// `simulate --plot`: every output against time, one panel per unit.
pub fn simulation(
    result: &powerbond::sim::SimResult,
    title: &str,
    path: &Path,
    format: Format,
) -> Result<(), Failure> {
    if result.t.is_empty() {
        return Err(anyhow!(
            "--plot {}: the run has no output rows to draw",
            path.display()
        )
        .into());
    }
    let fig = plot::result_panels(title, result);
    write(&fig, path, format)
}

/// `powerbond plot`.
pub fn csv(a: PlotArgs) -> Result<(), Failure> {
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| a.file.with_extension("png"));
    let format = image_format(&out, "--out")?;
    crate::output::refuse_input(&out, &[&a.file], "--out")?;
    let place = a.file.display().to_string();
    let bytes = powerbond::io::read_bounded(&a.file, powerbond::io::MAX_TABLE_BYTES)
        .map_err(|e| bad_input(anyhow!("reading {e}")))?;
    let text = std::str::from_utf8(&bytes)
        .map_err(|e| bad_input(anyhow!("{place}: not UTF-8 text ({e})")))?;
    let table = powerbond::sim::read_csv(text).map_err(|e| bad_input(anyhow!("{place}: {e}")))?;
    let title = a.title.clone().unwrap_or_else(|| {
        a.file
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default()
    });
    let fig = plot::csv_figure(&title, &table, &a.y, &place).map_err(|m| bad_input(anyhow!(m)))?;
    write(&fig, &out, format)?;
    std::io::Write::write_all(
        &mut std::io::stdout().lock(),
        format!("plot: {}\n", crate::term(&out.display().to_string())).as_bytes(),
    )?;
    Ok(())
}
