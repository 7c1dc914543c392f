//! Parser of expression strings (constitutive laws, modulations) into the IR.
//! (Being written; this stub keeps the API.)

use super::{Pool, E};

/// A syntax or name error at a byte offset of the source string.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ParseError {
    /// Byte offset in the source string (0-based).
    pub offset: usize,
    /// What is wrong.
    pub message: String,
}

/// Parse `src` into `pool`; `resolve` maps identifiers to expressions (None: unknown name).
pub fn parse(
    pool: &mut Pool,
    src: &str,
    resolve: &mut dyn FnMut(&mut Pool, &str) -> Option<E>,
) -> Result<E, ParseError> {
    let s = src.trim();
    if let Ok(v) = s.parse::<f64>() {
        return Ok(pool.c(v));
    }
    resolve(pool, s).ok_or(ParseError {
        offset: 0,
        message: format!("unknown name '{s}'"),
    })
}
