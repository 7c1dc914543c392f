//! Validation: [`ModelSpec`] → [`Model`], stage by stage.
//!
//! Components are expanded and `--set` overrides applied first; then, in order:
//! names and parameters ([`params`]), element types, keys and domains
//! ([`elements::declare`]), bonds, ports and domains ([`bonds`]), the names of the
//! elements' quantities, the signal names ([`blocks::declare`]), the elements' laws
//! ([`elements::laws`]), the signal blocks ([`blocks`]) and the outputs, monitors and
//! per-state tolerances ([`outputs`]). Each stage reports the first problem it finds, with
//! its place; a later stage may rely on what the earlier ones checked.
//!
//! Element types and signal block types are tables ([`elements::ELEMENTS`],
//! [`blocks::BLOCKS`]): one entry per type with its names, the keys it accepts and its
//! builder; the unknown-type and unknown-key messages list what the tables hold.

mod blocks;
mod bonds;
mod ctx;
mod elements;
mod fields;
mod outputs;
mod params;
pub(crate) mod revalue;

use crate::clock::{Deadline, WallClockStop};
use crate::graph::{Loc, Model};
use crate::spec::{ModelError, ModelSpec};
use ctx::Ctx;
use std::collections::HashMap;

/// The element types the reader accepts, for messages (the names in
/// [`elements::ELEMENTS`], then their modulated forms).
pub const ELEMENT_TYPES: &str =
    "Se, Sf, C, I, R, TF, GY, CF, IF, 0, 1, MSe, MSf, MC, MI, MR, MTF, MGY";

/// The signal block types the reader accepts, for messages (the names in
/// [`blocks::BLOCKS`]).
pub const BLOCK_TYPES: &str = "constant, gain, sum, product, integrator, first_order, second_order, transfer_function, limiter, step, ramp, sine, chirp, table, expression";

/// Validate a model as written: expand its components, apply its overrides, and check and
/// translate every parameter, element, bond, signal block and output into a [`Model`].
/// The first problem found is returned with its place (file, line and column).
/// An error inside a submodel names the chain of instances
/// (`in instance 'axis' (lib/axis.toml:8:5): ...`).
pub fn build(spec: &ModelSpec) -> Result<Model, ModelError> {
    build_checked(spec).map(|(m, _)| m)
}

/// [`build`], and the checks it made on parameter values, for
/// [`revalue::Revalue`] to replay on other values of the parameters.
pub(crate) fn build_checked(spec: &ModelSpec) -> Result<(Model, Vec<ctx::ValueCheck>), ModelError> {
    build_flat(spec, None).map_err(|s| match s {
        LoadStop::Model(e) => super::submodel::with_chain(spec, e),
        // (no deadline: never)
        LoadStop::Clock(e) => ModelError::new(
            crate::spec::ErrorKind::Io,
            Loc::default(),
            format!("the wall-clock limit was used up while {}", e.stage),
        ),
    })
}

/// [`build`] under a wall-clock deadline (the CLI's `--wall-clock-limit`, which counts
/// loading the model too): looked at between the stages and while the components are
/// expanded; when it has passed, the error is `CompileError::WallClockLimit`
/// (`stopped while building the model: STAGE`) at the model's file, class `Failed`.
pub fn build_within(spec: &ModelSpec, deadline: Option<&Deadline>) -> Result<Model, crate::Error> {
    build_flat(spec, deadline)
        .map(|(m, _)| m)
        .map_err(|s| match s {
            LoadStop::Model(e) => crate::Error::Model(super::submodel::with_chain(spec, e)),
            LoadStop::Clock(e) => crate::Error::wall_clock(&spec.file, e),
        })
}

/// What stopped loading a model under a deadline ([`build_within`]): a problem of the
/// model, or the wall-clock limit.
#[derive(Debug)]
pub(crate) enum LoadStop {
    /// The model is wrong (exit code 2 in the CLI).
    Model(ModelError),
    /// The limit was used up (exit code 3).
    Clock(WallClockStop),
}

impl From<ModelError> for LoadStop {
    fn from(e: ModelError) -> Self {
        LoadStop::Model(e)
    }
}

fn build_flat(
    spec: &ModelSpec,
    deadline: Option<&Deadline>,
) -> Result<(Model, Vec<ctx::ValueCheck>), LoadStop> {
    let at = |stage: &str| -> Result<(), LoadStop> {
        deadline.map_or(Ok(()), |d| {
            d.check(&format!("building the model: {stage}"))
                .map_err(LoadStop::Clock)
        })
    };
    at("expanding the components")?;
    let mut spec = spec.clone();
    let mut stopped = None;
    crate::components::expand_within(&mut spec, deadline, &mut stopped)?;
    if let Some(e) = stopped {
        return Err(LoadStop::Clock(e));
    }
    at("applying the overrides")?;
    params::apply_overrides(&mut spec)?;
    let file = spec.file.clone();
    let floc = |l: &Loc| -> Loc {
        let mut l = l.clone();
        if l.file.is_empty() {
            l.file = file.clone();
        }
        l
    };
    let mut ctx = Ctx {
        model: Model {
            name: spec.name.clone(),
            description: spec.description.clone(),
            sim: spec.sim.clone(),
            ..Default::default()
        },
        names: HashMap::new(),
        checks: Vec::new(),
    };
    if spec.name.is_empty() {
        ctx.model.name = std::path::Path::new(&file)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "model".into());
    }

    at("the parameters")?;
    let seen = params::check_names(&spec, &floc)?;
    params::params(&mut ctx, &spec, &seen, &floc)?;
    let ranges = check_bounds(&ctx.model, &spec)?;
    ctx.checks.extend(ranges);
    at("the elements")?;
    let defs = elements::declare(&mut ctx, &spec, &floc)?;
    let kinds: Vec<elements::Kind> = defs.iter().map(|d| d.kind).collect();
    at("the bonds")?;
    bonds::connect(&mut ctx, &spec, &kinds, &floc)?;
    elements::name_quantities(&mut ctx, &spec, &defs)?;
    bonds::name_quantities(&mut ctx, &spec)?;
    at("the signal blocks")?;
    let block_syms = blocks::declare(&mut ctx, &spec, &floc)?;
    at("the element laws")?;
    elements::laws(&mut ctx, &spec, &defs, &floc)?;
    at("the signal blocks")?;
    for (k, (b, &out)) in spec.blocks.iter().zip(&block_syms).enumerate() {
        if k % 1024 == 1023 {
            at("the signal blocks")?;
        }
        blocks::build_block(&mut ctx, b, out, &floc)?;
    }
    blocks::check_depth(&ctx.model)?;
    at("the outputs")?;
    outputs::outputs(&mut ctx, &spec, &floc)?;
    at("checking the units")?;
    crate::dims::check(&spec, &ctx.model)?;
    Ok((ctx.model, ctx.checks))
}

/// The declared ranges of submodel parameters, on the values after `--set`; returns
/// them as checks to replay.
fn check_bounds(model: &Model, spec: &ModelSpec) -> Result<Vec<ctx::ValueCheck>, ModelError> {
    let mut checks = Vec::new();
    for b in &spec.bounds {
        if let Some(i) = model.params.iter().position(|p| p.name == b.name) {
            let p = &model.params[i];
            checks.push(ctx::ValueCheck::Range(i, b.min, b.max));
            let (inst, name) = b.name.rsplit_once('.').unwrap_or(("", &b.name));
            let loc = spec
                .params
                .iter()
                .find(|p| p.name == b.name)
                .map(|p| p.value.loc.clone())
                .filter(|l| !l.file.is_empty())
                .unwrap_or_else(|| b.loc.clone());
            super::submodel::range(inst, name, p.value, b.min, b.max, &b.unit, &loc)?;
        }
    }
    Ok(checks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_type_lists_are_the_tables() {
        assert_eq!(ELEMENT_TYPES, elements::element_types());
        assert_eq!(BLOCK_TYPES, blocks::block_types());
    }

    #[test]
    fn every_spelling_of_a_type_names_one_entry() {
        let mut spellings = Vec::new();
        for d in elements::ELEMENTS {
            for n in std::iter::once(d.name)
                .chain(d.modulated)
                .chain(d.aliases.iter().copied())
            {
                let found = elements::element_def(n).map(|x| x.name);
                assert_eq!(found, Some(d.name), "{n}");
                spellings.push(n);
            }
        }
        for d in blocks::BLOCKS {
            assert_eq!(blocks::block_def(d.name).map(|x| x.name), Some(d.name));
            spellings.push(d.name);
        }
        let n = spellings.len();
        spellings.sort_unstable();
        spellings.dedup();
        assert_eq!(spellings.len(), n, "a type name is used twice");
        assert!(elements::element_def("Q").is_none() && blocks::block_def("Gain").is_none());
    }
}
