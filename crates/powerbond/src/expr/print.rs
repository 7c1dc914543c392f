//! Printing expressions as readable text and as LaTeX. (Being written; stub.)

use super::{Pool, E};

/// Readable infix text.
pub fn to_text(pool: &Pool, e: E) -> String {
    format!("{:?}", pool.node(e))
}

/// LaTeX math.
pub fn to_latex(pool: &Pool, e: E) -> String {
    to_text(pool, e)
}
