//! Models out of powerbond: portable C code ([`c`]) and Functional Mock-up Units.
//!
//! The back ends read a compiled [`crate::compile::System`] through
//! [`crate::compile::ExportView`] and write its expressions as C99 (libm only); what they
//! cannot write is refused with [`ExportError::Unsupported`] before anything is written.

pub mod c;
mod c_text;
mod emit;
pub mod fmu;
mod fmu2;
mod fmu3;

use std::path::{Path, PathBuf};

/// Why a model could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The model uses a feature the back end cannot write.
    #[error("cannot export {place}: {feature} is not supported by the C back end")]
    Unsupported {
        /// The feature.
        feature: String,
        /// Where it is used.
        place: String,
    },
    /// No C compiler could be run to build the FMU's binary.
    #[error("no C compiler found ('{cc}': {reason}): install one (gcc, clang), set CC, or export with --sources-only")]
    NoCompiler {
        /// The compiler tried.
        cc: String,
        /// Why it could not run.
        reason: String,
    },
    /// The C compiler failed on the generated code (an internal error of the back end).
    #[error("internal error: '{cc}' failed on the generated code:\n{stderr}")]
    Compile {
        /// The compiler.
        cc: String,
        /// Its messages.
        stderr: String,
    },
    /// Writing the output failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

impl ExportError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        ExportError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Text safe inside a C comment: no comment end, no control characters.
pub(crate) fn c_comment(s: &str) -> String {
    s.replace("*/", "* /")
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}

/// A C string literal of `s` (UTF-8 bytes; quotes, backslashes, `?` (trigraphs) and
/// everything outside printable ASCII escaped in octal).
pub(crate) fn c_string(s: &str) -> String {
    let mut out = String::from("\"");
    for b in s.bytes() {
        match b {
            b'"' => out.push_str("\\\""),
            b'\\' => out.push_str("\\\\"),
            b'?' => out.push_str("\\?"),
            0x20..=0x7e => out.push(b as char),
            _ => out.push_str(&format!("\\{b:03o}")),
        }
    }
    out.push('"');
    out
}

/// Write the C code of a model into the folder `dir` (created when missing): `PREFIX.h` and
/// `PREFIX.c`, each written to a temporary file beside it and renamed, so a failure
/// leaves no partial file. Returns the paths written.
pub fn write_c(dir: &Path, code: &c::CCode) -> Result<Vec<PathBuf>, ExportError> {
    std::fs::create_dir_all(dir).map_err(|e| ExportError::io(dir, e))?;
    let mut written = Vec::new();
    for (name, text) in [
        (format!("{}.h", code.prefix), &code.header),
        (format!("{}.c", code.prefix), &code.source),
    ] {
        let path = dir.join(name);
        write_atomic(&path, text.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

/// Write `bytes` to `path` through a temporary file in the same folder, renamed into place.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ExportError> {
    use std::io::Write as _;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(|e| ExportError::io(path, e))?;
    tmp.write_all(bytes).map_err(|e| ExportError::io(path, e))?;
    tmp.persist(path)
        .map_err(|e| ExportError::io(path, e.error))?;
    Ok(())
}
