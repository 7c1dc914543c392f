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
pub use build::{build, build_within, BLOCK_TYPES, ELEMENT_TYPES};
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

/// Read a model file and build it ([`build_within`]) under a wall-clock deadline, `sets`
/// applied (`name = value`, as `--set`) between reading and building. The deadline is
/// looked at after reading and between the building stages; when it has passed, the
/// error is `CompileError::WallClockLimit` (`stopped while reading the
/// model` or `while building the model: STAGE`).
pub fn load_within(
    path: &std::path::Path,
    sets: &[(String, String)],
    deadline: Option<&crate::clock::Deadline>,
) -> Result<crate::graph::Model, crate::Error> {
    let mut spec = read_model_file(path)?;
    if let Some(d) = deadline {
        d.check("reading the model")
            .map_err(|e| crate::Error::wall_clock(&spec.file, e))?;
    }
    for (name, value) in sets {
        spec.set(name, value);
    }
    build_within(&spec, deadline)
}
