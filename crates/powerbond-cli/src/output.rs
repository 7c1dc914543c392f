//! Output files of the tool, each written atomically ([`powerbond::io::write`]): to a
//! temporary file beside the target, renamed on success, so a full disk or an
//! interruption never leaves half a file under the final name.

use crate::plot;
use std::path::Path;

/// Write `bytes` to `path` atomically.
pub fn save(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    powerbond::io::write::write_bytes(path, bytes)?;
    Ok(())
}

/// Draw `fig` into `path` as PNG, atomically.
pub fn save_png(fig: &plot::Figure, path: &Path) -> anyhow::Result<()> {
    let bytes =
        plot::render_png(fig).map_err(|e| anyhow::anyhow!("drawing {}: {e}", path.display()))?;
    save(path, &bytes)
}

/// Draw `fig` into `path` as SVG, atomically.
pub fn save_svg(fig: &plot::Figure, path: &Path) -> anyhow::Result<()> {
    let text =
        plot::render_svg(fig).map_err(|e| anyhow::anyhow!("drawing {}: {e}", path.display()))?;
    save(path, text.as_bytes())
}

/// Write a simulation result as CSV into `path`, atomically.
pub fn save_csv(sim: &powerbond::sim::SimResult, path: &Path) -> anyhow::Result<()> {
    powerbond::io::write_atomic(path, |w| sim.write_csv(w))?;
    Ok(())
}

/// Refuse an output path that is one of the inputs (`simulate m.toml -o m.toml` would
/// overwrite the model): the same file after resolving links and `..`.
pub fn refuse_input(out: &Path, inputs: &[&Path], flag: &str) -> Result<(), crate::Failure> {
    let Ok(o) = std::fs::canonicalize(out) else {
        return Ok(()); // a new file is no input
    };
    for i in inputs {
        if std::fs::canonicalize(i).is_ok_and(|i| i == o) {
            return Err(crate::bad_input(anyhow::anyhow!(
                "{flag} {}: the output is an input of this command ({}); choose another file",
                out.display(),
                i.display()
            )));
        }
    }
    Ok(())
}
