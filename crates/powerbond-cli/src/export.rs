//! `powerbond export`: a model as portable C code (`export c`); the code generation is the
//! library's [`powerbond::export`].

use crate::{bad_input, compile_model, failure, Failure};
use powerbond::export::{self as ex, ExportError};
use std::path::PathBuf;

/// Arguments of `powerbond export`.
#[derive(clap::Args)]
pub struct ExportArgs {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand)]
enum What {
    /// Write the model as C99 code (libm only): PREFIX.h and PREFIX.c in the folder --out,
    /// PREFIX being the model's name as a C identifier.
    C {
        /// Model file (TOML).
        file: PathBuf,
        /// Folder to write into (created when missing).
        #[arg(long, short)]
        out: PathBuf,
        /// Override a parameter's default value: NAME=VALUE ("P_S=210 bar").
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
}

fn export_failure(e: ExportError) -> Failure {
    match e {
        ExportError::Unsupported { .. } => bad_input(e),
        ExportError::Io { .. } => Failure::from(anyhow::Error::from(e)),
    }
}

/// `powerbond export`.
pub fn export(a: ExportArgs) -> Result<(), Failure> {
    match a.what {
        What::C { file, out, set } => {
            crate::output::refuse_input(&out, &[&file], "--out")?;
            let mut spec = powerbond::model::read_model_file(&file).map_err(failure)?;
            for s in &set {
                let (name, value) = crate::parse_set(s)?;
                spec.set(&name, &value);
            }
            let model = powerbond::model::build(&spec).map_err(failure)?;
            let sys = compile_model(&model, false)?;
            let code = ex::c::generate(&model, &sys).map_err(|e| {
                export_failure(match e {
                    ExportError::Unsupported { feature, place } => ExportError::Unsupported {
                        feature,
                        place: format!("{place} ({})", file.display()),
                    },
                    other => other,
                })
            })?;
            for p in ex::write_c(&out, &code).map_err(export_failure)? {
                println!("wrote {}", p.display());
            }
            Ok(())
        }
    }
}
