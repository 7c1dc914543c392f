//! Errors of reading and validating a model, each with its place.

use crate::graph::Loc;
use std::fmt;

/// What kind of problem a [`ModelError`] reports (stable, for tests and tools).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// The text is not valid TOML (or too large or too deeply nested to read).
    Syntax,
    /// The file could not be read (missing, unreadable, a directory, ...): a problem of
    /// the environment, not of the model; the place is the file with line 0.
    Io,
    /// The file is not UTF-8 text (binary data?); the place is the first bad byte.
    Encoding,
    /// A value has the wrong TOML type (a table where a string was expected, ...).
    Type,
    /// Unknown element, block or component type.
    UnknownType,
    /// Unknown key in a table.
    UnknownKey,
    /// A name that refers to nothing (element, port, parameter, signal).
    UnknownName,
    /// A port that the element does not have, or a port used twice.
    Port,
    /// A required field is missing.
    Missing,
    /// A unit that does not fit the quantity, or an unknown unit.
    Unit,
    /// A name declared twice.
    Duplicate,
    /// A bond that joins nothing, an element left unconnected, or a bond from an element to itself.
    Connection,
    /// Two physical domains joined without a TF or GY.
    Domain,
    /// A value that is not physical (negative mass, zero volume, NaN, ...).
    NonPhysical,
    /// An expression that cannot be parsed.
    Expression,
    /// A cycle among derived parameters or among signal blocks without a state.
    Cycle,
    /// The format version is not supported.
    Version,
}

/// A problem found in a model, with the place it was found.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError {
    /// Where (file, line, column).
    pub loc: Loc,
    /// What kind.
    pub kind: ErrorKind,
    /// The message, naming the element, port or parameter concerned.
    pub message: String,
}

impl ModelError {
    /// A new error.
    pub fn new(kind: ErrorKind, loc: Loc, message: impl Into<String>) -> Self {
        ModelError {
            loc,
            kind,
            message: message.into(),
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.loc, self.message)
    }
}

impl std::error::Error for ModelError {}

/// Maps byte offsets of a source text to lines and columns.
#[derive(Clone, Debug)]
pub struct SourceMap {
    file: String,
    line_starts: Vec<usize>,
    text: String,
}

impl SourceMap {
    /// Index a source text.
    pub fn new(file: impl Into<String>, text: &str) -> Self {
        let mut line_starts = vec![0];
        for (i, b) in text.bytes().enumerate() {
            if b == b'\n' {
                line_starts.push(i + 1);
            }
        }
        SourceMap {
            file: file.into(),
            line_starts,
            text: text.to_string(),
        }
    }

    /// The place of a byte offset (1-based line and character column).
    pub fn loc(&self, offset: usize) -> Loc {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset);
        let start = self.line_starts[line.saturating_sub(1)];
        let col = self
            .text
            .get(start..offset)
            .map(|s| s.chars().count())
            .unwrap_or(offset - start)
            + 1;
        Loc {
            file: self.file.clone(),
            line,
            col,
        }
    }

    /// The whole source text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The file name.
    pub fn file(&self) -> &str {
        &self.file
    }
}
