//! `powerbond export`: a model as portable C code (`export c`) or an FMU (`export fmu`);
//! the code generation is the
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
    /// Write the model as a Functional Mock-up Unit (FMI 3.0 or 2.0; model exchange and/or
    /// co-simulation) with its sources, a binary for this machine and the model file.
    Fmu {
        /// Model file (TOML).
        file: PathBuf,
        /// The FMU to write (.fmu).
        #[arg(long, short)]
        out: PathBuf,
        /// FMI version: 3 (FMI 3.0) or 2 (FMI 2.0, for importers that read only 2.0).
        #[arg(long, default_value = "3")]
        fmi: u32,
        /// Interfaces: model exchange, co-simulation or both.
        #[arg(long, value_enum, default_value = "both")]
        kind: KindArg,
        /// Default internal step of co-simulation (seconds; the importer can change it
        /// through the parameter solver.step).
        #[arg(long, default_value = "1e-4")]
        step: f64,
        /// Internal integrator of co-simulation.
        #[arg(long, value_enum, default_value = "fixed-rk4")]
        solver: SolverArg,
        /// Sources only: no binary (no C compiler needed).
        #[arg(long)]
        sources_only: bool,
        /// Override a parameter's default value: NAME=VALUE ("P_S=210 bar").
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum KindArg {
    Me,
    Cs,
    Both,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum SolverArg {
    FixedRk4,
    FixedEulerImplicit,
}

fn export_failure(e: ExportError) -> Failure {
    match e {
        ExportError::Unsupported { .. } => bad_input(e),
        _ => Failure::from(anyhow::Error::from(e)),
    }
}

fn placed(file: &std::path::Path) -> impl Fn(ExportError) -> Failure + '_ {
    move |e| {
        export_failure(match e {
            ExportError::Unsupported { feature, place } => ExportError::Unsupported {
                feature,
                place: format!("{place} ({})", file.display()),
            },
            other => other,
        })
    }
}

fn load(
    file: &std::path::Path,
    set: &[String],
) -> Result<(powerbond::graph::Model, powerbond::compile::System), Failure> {
    let mut spec = powerbond::model::read_model_file(file).map_err(failure)?;
    for s in set {
        let (name, value) = crate::parse_set(s)?;
        spec.set(&name, &value);
    }
    let model = powerbond::model::build(&spec).map_err(failure)?;
    let sys = compile_model(&model, false)?;
    Ok((model, sys))
}

/// `powerbond export`.
pub fn export(a: ExportArgs) -> Result<(), Failure> {
    match a.what {
        What::Fmu {
            file,
            out,
            fmi,
            kind,
            step,
            solver,
            sources_only,
            set,
        } => {
            crate::output::refuse_input(&out, &[&file], "--out")?;
            let version = match fmi {
                3 => ex::fmu::FmiVersion::V3,
                2 => ex::fmu::FmiVersion::V2,
                _ => {
                    return Err(bad_input(anyhow::anyhow!(
                        "--fmi {fmi}: expected 3 (FMI 3.0) or 2 (FMI 2.0)"
                    )))
                }
            };
            if !(step > 0.0 && step.is_finite()) {
                return Err(bad_input(anyhow::anyhow!(
                    "--step {step}: expected a positive number of seconds"
                )));
            }
            let (model, sys) = load(&file, &set)?;
            let opts = ex::fmu::FmuOptions {
                fmi: version,
                kind: match kind {
                    KindArg::Me => ex::fmu::Kind::ModelExchange,
                    KindArg::Cs => ex::fmu::Kind::CoSimulation,
                    KindArg::Both => ex::fmu::Kind::Both,
                },
                step,
                solver: match solver {
                    SolverArg::FixedRk4 => ex::fmu::CsSolver::Rk4,
                    SolverArg::FixedEulerImplicit => ex::fmu::CsSolver::EulerImplicit,
                },
                sources_only,
                model_file: Some(file.clone()),
                cc: None,
            };
            ex::fmu::export_fmu(&model, &sys, &opts, &out).map_err(placed(&file))?;
            println!("wrote {}", out.display());
            Ok(())
        }
        What::C { file, out, set } => {
            crate::output::refuse_input(&out, &[&file], "--out")?;
            let (model, sys) = load(&file, &set)?;
            let code = ex::c::generate(&model, &sys).map_err(placed(&file))?;
            for p in ex::write_c(&out, &code).map_err(export_failure)? {
                println!("wrote {}", p.display());
            }
            Ok(())
        }
    }
}
