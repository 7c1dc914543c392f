//! Files at the edge of the library: reading input files within a size limit without
//! blocking on a device or a pipe ([`read`]), writing output files so that a failure
//! never leaves half a file under the final name ([`write`]), locking an output folder
//! against a second process ([`lock`]), and escaping untrusted text for the terminal and
//! for the formats written ([`escape`]).
//!
//! Every path a front-end reads (model, experiment, result CSV, sweep table) goes through
//! [`read::read_bounded`]; every file it writes through [`write::write_atomic`] or
//! [`write::AtomicFile`].

pub mod escape;
pub mod lock;
pub mod read;
pub mod write;

pub use escape::{csv_field, dot_string, latex_text, terminal, terminal_text, xml_text};
pub use lock::{FolderLock, LockError};
pub use read::{read_bounded, read_text_bounded, ReadError, MAX_TABLE_BYTES};
pub use write::{write_atomic, AtomicFile, WriteError};
