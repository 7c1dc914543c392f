//! `powerbond completions` and `powerbond man`: shell completion scripts and manual pages
//! generated from the command-line definition itself, so they never disagree with
//! `--help`.

use crate::{Cli, Failure};
use anyhow::Context;
use clap::CommandFactory;
use std::io::Write as _;
use std::path::PathBuf;

/// Arguments of `powerbond completions`.
#[derive(clap::Args)]
pub struct CompletionsArgs {
    /// Shell to complete for.
    #[arg(value_enum)]
    shell: clap_complete::Shell,
}

/// Arguments of `powerbond man`.
#[derive(clap::Args)]
pub struct ManArgs {
    /// Folder to write powerbond.1 and one page per subcommand (powerbond-simulate.1, ...)
    /// into; without it, the main page is written to standard output.
    #[arg(long, short)]
    out: Option<PathBuf>,
}

/// `powerbond completions SHELL`: the script on standard output.
///
/// Install, for example: `powerbond completions bash > ~/.local/share/bash-completion/completions/powerbond`,
/// `powerbond completions zsh > ~/.zfunc/_powerbond`,
/// `powerbond completions fish > ~/.config/fish/completions/powerbond.fish`.
pub fn completions(a: CompletionsArgs) -> Result<(), Failure> {
    let mut cmd = Cli::command();
    let mut buf = Vec::new();
    clap_complete::generate(a.shell, &mut cmd, "powerbond", &mut buf);
    std::io::stdout().lock().write_all(&buf)?;
    Ok(())
}

/// `powerbond man [--out DIR]`.
pub fn man(a: ManArgs) -> Result<(), Failure> {
    let cmd = Cli::command();
    match a.out {
        Some(dir) => {
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
            clap_mangen::generate_to(cmd, &dir)
                .with_context(|| format!("writing the manual pages into {}", dir.display()))?;
        }
        None => {
            let mut buf = Vec::new();
            clap_mangen::Man::new(cmd).render(&mut buf)?;
            std::io::stdout().lock().write_all(&buf)?;
        }
    }
    Ok(())
}
