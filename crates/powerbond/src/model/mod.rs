//! The model file format: reading, and validation into a [`crate::graph::Model`].
//!
//! The format is TOML, described with examples in docs/model-format.md.

pub(crate) mod build;
pub mod catalogue;
pub mod submodel;
mod toml;

pub use crate::spec::{
    BondSpec, ErrorKind, Field, InstanceSpec, Interface, ItemSpec, ModelError, ModelSpec,
    MonitorSpec, OutputSpec, ParamBound, ParamDecl, ParamSpec, PortSpec, SignalSpec, SourceMap,
    Spanned, Value,
};
pub use build::{build, BLOCK_TYPES, ELEMENT_TYPES};
pub(crate) use toml::guard_text;
pub use toml::{
    read_input_file, read_model_file, read_model_str, text_of, FORMAT_VERSION, MAX_FILE_BYTES,
    MAX_NESTING,
};

/// Read and validate a model file.
pub fn load(path: &std::path::Path) -> Result<crate::graph::Model, ModelError> {
    build(&read_model_file(path)?)
}

/// Read and validate a model from text (`file` names it in messages).
pub fn load_str(file: &str, text: &str) -> Result<crate::graph::Model, ModelError> {
    build(&read_model_str(file, text)?)
}
