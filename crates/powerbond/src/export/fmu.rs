//! Functional Mock-up Units (FMI 3.0 and 2.0, model exchange and co-simulation) from the C
//! back end.
//!
//! An FMU is a zip archive with `modelDescription.xml`, the C sources under `sources/`
//! (the model's [`super::c`] code and an FMI wrapper written here, [`super::fmu2`] or
//! [`super::fmu3`]; the FMI declarations the wrapper needs are written out in it, no
//! Modelica Association header is shipped; FMI 3 adds `sources/buildDescription.xml`), the
//! shared library compiled at export with the machine's C compiler
//! (`binaries/x86_64-linux/PREFIX.so` for FMI 3, `binaries/linux64/PREFIX.so` for FMI 2),
//! and the model's TOML under `resources/` for provenance.
//!
//! Variables: every parameter (given ones `causality="parameter"`, `variability="tunable"`
//! with their SI start values; derived ones `calculatedParameter`), the co-simulation
//! internal step `solver.step` (a tunable parameter, s), the states (`initial="calculated"`,
//! from the parameters), their derivatives `der(NAME)` and the outputs, with SI units as
//! `UnitDefinitions`. `ModelStructure` lists the outputs' and derivatives' dependencies on
//! the states from the expressions and the Jacobian pattern. Event indicators are the
//! switching functions; time events (sources switching) are announced as
//! `nextEventTime`. Co-simulation integrates with fixed steps of `solver.step` (RK4 or
//! linearly implicit Euler) and locates a sign change of a switching function inside a
//! step by bisection, stepping to just past it.

use super::c::CCode;
use super::{write_atomic, ExportError};
use crate::compile::output_units::si_symbol;
use crate::compile::{System, Unit};
use crate::expr::Var;
use crate::graph::{Atol, Model};
use crate::units::Dimension;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Which interfaces the FMU provides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Model exchange only.
    ModelExchange,
    /// Co-simulation only.
    CoSimulation,
    /// Both.
    Both,
}

/// The fixed-step integrator of co-simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CsSolver {
    /// Classical fourth-order Runge-Kutta.
    Rk4,
    /// Linearly implicit Euler with the exact Jacobian.
    EulerImplicit,
}

/// The version of the Functional Mock-up Interface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0 (for importers that read only 2.0, such as 20-sim).
    V2,
    /// FMI 3.0 (the default).
    V3,
}

/// Options of [`export_fmu`].
#[derive(Clone, Debug)]
pub struct FmuOptions {
    /// FMI 3.0 (default) or 2.0.
    pub fmi: FmiVersion,
    /// Model exchange, co-simulation or both.
    pub kind: Kind,
    /// Default internal step of co-simulation (s); the importer can change it through the
    /// parameter `solver.step`.
    pub step: f64,
    /// Co-simulation integrator.
    pub solver: CsSolver,
    /// Do not compile: the FMU carries sources only.
    pub sources_only: bool,
    /// The model's file, copied under `resources/` (none for a model built in code).
    pub model_file: Option<PathBuf>,
    /// The C compiler (default: `$CC`, else `cc`).
    pub cc: Option<String>,
}

impl Default for FmuOptions {
    fn default() -> Self {
        FmuOptions {
            fmi: FmiVersion::V3,
            kind: Kind::Both,
            step: 1e-4,
            solver: CsSolver::Rk4,
            sources_only: false,
            model_file: None,
            cc: None,
        }
    }
}
/// Text with the five XML special characters escaped (and control characters, which XML
/// 1.0 cannot carry, as spaces).
pub fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            '\t' | '\n' | '\r' => o.push(c),
            c if c.is_control() => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

fn fnv(bytes: &[u8], seed: u64) -> u64 {
    let mut h = 0xcbf29ce484222325u64 ^ seed;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// One scalar variable of the description.
pub(super) struct VarDesc {
    pub name: String,
    pub description: String,
    pub causality: &'static str,
    pub variability: &'static str,
    pub initial: Option<&'static str>,
    pub start: Option<f64>,
    pub unit: Option<String>,
    /// The 1-based position of the state this is the derivative of.
    pub derivative: Option<usize>,
    /// The declared nominal (states only; see [`state_nominals`]).
    pub nominal: Option<f64>,
}

fn unit_of_dim(d: Option<Dimension>) -> Option<(String, Dimension)> {
    let d = d?;
    if d.is_dimensionless() {
        return None;
    }
    Some((si_symbol(d), d))
}

/// Everything of the FMU but the binary: description and sources.
pub struct FmuFiles {
    /// `modelDescription.xml`.
    pub description: String,
    /// The model's C code.
    pub code: CCode,
    /// The FMI wrapper (`sources/fmi3.c` or `sources/fmi2.c`).
    pub wrapper: String,
    /// The wrapper's file name: `fmi3.c` or `fmi2.c`.
    pub wrapper_name: String,
    /// `sources/buildDescription.xml` (FMI 3 only).
    pub build_description: Option<String>,
}

/// The variables and structure common to both FMI versions. Variables are numbered from 0
/// in the order of `vars` (parameters, `solver.step`, states, derivatives, outputs); a
/// dependency list names them 1-based (the FMI 2 index, and the FMI 3 value reference).
pub(super) struct Layout {
    pub vars: Vec<VarDesc>,
    pub units: Vec<(String, Dimension)>,
    /// (output column k, its variable) — a variable of a state for an output that is it.
    pub out_index: Vec<(usize, usize)>,
    pub state_base: usize,
    pub der_base: usize,
    /// (output variable, its state dependencies), by variable.
    pub outs: Vec<(usize, Vec<usize>)>,
    /// (derivative variable, its state dependencies).
    pub ders: Vec<(usize, Vec<usize>)>,
    /// The state dependencies of each switching function.
    pub roots: Vec<Vec<usize>>,
    /// Initial unknowns (variables).
    pub init: Vec<usize>,
    /// The declared nominal of each state ([`state_nominals`]).
    pub nominals: Vec<f64>,
}

impl Layout {
    /// State dependencies as the 1-based numbers of their variables, space-separated.
    pub fn dep_text(&self, d: &[usize]) -> String {
        d.iter()
            .map(|j| (self.state_base + j + 1).to_string())
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// Per variable: its kind (0 given parameter, 1 derived parameter, 2 internal step,
    /// 3 state, 4 derivative, 5 output) and its index among those.
    pub fn kinds(&self, np: usize, n: usize) -> (Vec<usize>, Vec<usize>) {
        let nvars = self.vars.len();
        let mut kind = vec![0usize; nvars];
        let mut index = vec![0usize; nvars];
        for i in 0..np {
            kind[i] = usize::from(self.vars[i].causality == "calculatedParameter");
            index[i] = i;
        }
        kind[np] = 2;
        for i in 0..n {
            kind[self.state_base + i] = 3;
            index[self.state_base + i] = i;
            kind[self.der_base + i] = 4;
            index[self.der_base + i] = i;
        }
        for &(k, idx) in &self.out_index {
            if kind[idx] != 3 {
                kind[idx] = 5;
                index[idx] = k;
            }
        }
        (kind, index)
    }

    /// `<UnitDefinitions>` (the same in FMI 2 and 3), empty without units.
    pub fn units_xml(&self) -> String {
        let mut x = String::new();
        if self.units.is_empty() {
            return x;
        }
        x.push_str("  <UnitDefinitions>\n");
        for (s, d) in &self.units {
            let mut base = String::new();
            for (k, name) in ["m", "kg", "s", "A", "K", "mol", "cd"].iter().enumerate() {
                if d.exps[k] != 0 {
                    let _ = write!(base, " {name}=\"{}\"", d.exps[k]);
                }
            }
            let _ = writeln!(
                x,
                "    <Unit name=\"{}\"><BaseUnit{base}/></Unit>",
                xml_escape(s)
            );
        }
        x.push_str("  </UnitDefinitions>\n");
        x
    }
}

/// `<DefaultExperiment>` from the model's `[simulation]`.
pub(super) fn default_experiment(model: &Model) -> String {
    let sim = &model.sim;
    format!(
        "  <DefaultExperiment startTime=\"{:?}\" stopTime=\"{:?}\" tolerance=\"{:?}\" stepSize=\"{:?}\"/>\n",
        sim.t_start, sim.t_end, sim.rtol, sim.dt_out
    )
}

/// A GUID-like token from the hash of `src`.
pub(super) fn guid_of(src: &str) -> String {
    let (h1, h2) = (fnv(src.as_bytes(), 0), fnv(src.as_bytes(), 0x5bd1e995));
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        h1 >> 32,
        (h1 >> 16) & 0xffff,
        h1 & 0xffff,
        h2 >> 48,
        h2 & 0xffff_ffff_ffff
    )
}

/// The nominal of each state as the FMU declares it (`nominal` in modelDescription.xml, and
/// `fmi3GetNominalsOfContinuousStates` / `fmi2GetNominalsOfContinuousStates`), in the
/// state's SI units.
///
/// Importers take a state's absolute tolerance from its nominal: FMPy's CVODE as
/// `atol_i = rtol * nominal_i`. So the nominal is chosen such that this gives,
/// at the model's own `[simulation]` rtol, an absolute tolerance no looser than
/// `powerbond simulate` uses: with `atol = "nominal"` it is the state's nominal magnitude
/// ([`System::nominals`], at the default parameters), with a value `atol = a` the smaller of
/// that magnitude and `a / rtol`. A state the model integrates with an absolute tolerance
/// far below its magnitude (a draining tank whose level goes to zero under a square root)
/// is then integrated so by the importer too, instead of with `rtol` times its magnitude.
pub fn state_nominals(model: &Model, sys: &System) -> Vec<f64> {
    let magnitude = sys.nominals();
    match model.sim.atol {
        Atol::Nominal => magnitude,
        Atol::Value(a) => {
            let scale = a / model.sim.rtol;
            if !(scale.is_finite() && scale > 0.0) {
                return magnitude;
            }
            magnitude.into_iter().map(|v| v.min(scale)).collect()
        }
    }
}

/// Per-state nominal magnitudes as a C initializer.
pub(super) fn nominals_c(nominals: &[f64]) -> String {
    if nominals.is_empty() {
        "1.0".to_string()
    } else {
        nominals
            .iter()
            .map(|&v| super::emit::lit(v))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// A C initializer of integers.
pub(super) fn ints_c(v: &[usize]) -> String {
    v.iter()
        .map(|a| a.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

pub(super) fn layout(model: &Model, sys: &System, opts: &FmuOptions, code: &CCode) -> Layout {
    let v = sys.export_view();
    let n = code.sizes.states;
    let mut vars: Vec<VarDesc> = Vec::new();
    let mut units: Vec<(String, Dimension)> = Vec::new();
    let mut add_unit = |u: Option<(String, Dimension)>| -> Option<String> {
        let (s, d) = u?;
        if !units.iter().any(|(a, _)| *a == s) {
            units.push((s.clone(), d));
        }
        Some(s)
    };
    for (i, p) in model.params.iter().enumerate() {
        let derived = v.derived.get(i).is_some_and(|d| d.is_some());
        vars.push(VarDesc {
            name: p.name.clone(),
            description: p.description.clone(),
            causality: if derived {
                "calculatedParameter"
            } else {
                "parameter"
            },
            variability: "tunable",
            initial: Some(if derived { "calculated" } else { "exact" }),
            start: (!derived).then(|| v.params[i]),
            unit: add_unit(unit_of_dim(p.dim)),
            derivative: None,
            nominal: None,
        });
    }
    // the internal step (always present: the wrapper is the same)
    vars.push(VarDesc {
        name: "solver.step".into(),
        description: "internal fixed step of co-simulation".into(),
        causality: "parameter",
        variability: "tunable",
        initial: Some("exact"),
        start: Some(opts.step),
        unit: add_unit(unit_of_dim(Some(Dimension::new(0, 0, 1, 0, 0, 0, 0)))),
        derivative: None,
        nominal: None,
    });
    let state_base = vars.len();
    // outputs that are exactly a state of the same name are the state itself
    let out_is_state: Vec<Option<usize>> = v
        .outputs
        .iter()
        .zip(v.output_names)
        .map(|(&e, name)| match v.pool.node(e) {
            crate::expr::Node::Var(Var::State(j)) if v.state_names[j as usize] == *name => {
                Some(j as usize)
            }
            _ => None,
        })
        .collect();
    let nominals = state_nominals(model, sys);
    for (i, s) in v.state_names.iter().enumerate() {
        let output = out_is_state.contains(&Some(i));
        vars.push(VarDesc {
            name: s.clone(),
            description: "state".into(),
            causality: if output { "output" } else { "local" },
            variability: "continuous",
            initial: Some("calculated"),
            start: None,
            unit: None,
            derivative: None,
            nominal: nominals.get(i).copied(),
        });
    }
    let der_base = vars.len();
    for (i, s) in v.state_names.iter().enumerate() {
        vars.push(VarDesc {
            name: format!("der({s})"),
            description: format!("time derivative of {s}"),
            causality: "local",
            variability: "continuous",
            initial: Some("calculated"),
            start: None,
            unit: None,
            derivative: Some(state_base + i + 1),
            nominal: None,
        });
    }
    let mut out_index = Vec::new();
    let mut taken: std::collections::HashSet<String> =
        vars.iter().map(|x| x.name.clone()).collect();
    for (k, name) in v.output_names.iter().enumerate() {
        if let Some(j) = out_is_state[k] {
            out_index.push((k, state_base + j));
            continue;
        }
        let mut nm = name.clone();
        while !taken.insert(nm.clone()) {
            nm.push_str("_out");
        }
        let unit = match sys.output_units().get(k) {
            Some(Unit::Si { dim, symbol }) => add_unit(Some((symbol.clone(), *dim))),
            _ => None,
        };
        out_index.push((k, vars.len()));
        vars.push(VarDesc {
            name: nm,
            description: format!("output {name}"),
            causality: "output",
            variability: "continuous",
            initial: Some("calculated"),
            start: None,
            unit,
            derivative: None,
            nominal: None,
        });
    }
    units.sort_by(|a, b| a.0.cmp(&b.0));

    // dependencies on states
    let pool = v.pool;
    let loop_cols: Vec<usize> = {
        let mut c = Vec::new();
        for &r in v.loop_residuals {
            c.extend(pool.state_deps(r).into_iter().map(|j| j as usize));
        }
        c.sort_unstable();
        c.dedup();
        c
    };
    let deps_of = |e| -> Vec<usize> {
        let vs = pool.vars_of(&[e]);
        let mut d: Vec<usize> = vs
            .iter()
            .filter_map(|w| match w {
                Var::State(j) => Some(*j as usize),
                _ => None,
            })
            .collect();
        if vs.iter().any(|w| matches!(w, Var::Loop(_))) {
            d.extend(&loop_cols);
        }
        d.sort_unstable();
        d.dedup();
        d
    };
    let mut outs: Vec<(usize, Vec<usize>)> = Vec::new();
    for &(k, idx) in &out_index {
        let d = deps_of(v.outputs[k]);
        if !outs.iter().any(|(i, _)| *i == idx) {
            outs.push((idx, d));
        }
    }
    outs.sort_by_key(|o| o.0);
    let roots: Vec<Vec<usize>> = v.roots.iter().map(|&e| deps_of(e)).collect();
    let mut ders: Vec<(usize, Vec<usize>)> = Vec::new();
    for i in 0..n {
        let mut d: Vec<usize> = v
            .jac_pattern
            .iter()
            .filter(|&&(r, _)| r == i)
            .map(|&(_, c)| c)
            .collect();
        d.sort_unstable();
        ders.push((der_base + i, d));
    }
    // Initial unknowns: outputs, calculated parameters, states and derivatives (they
    // depend on the parameters; no dependency list means all of them).
    let mut init: Vec<usize> = outs.iter().map(|o| o.0).collect();
    for (k, var) in vars.iter().enumerate() {
        if var.causality == "calculatedParameter" || (k >= state_base && k < der_base + n) {
            init.push(k);
        }
    }
    init.sort_unstable();
    init.dedup();
    Layout {
        vars,
        units,
        out_index,
        state_base,
        der_base,
        outs,
        ders,
        roots,
        init,
        nominals,
    }
}

/// The model description and sources of an FMU of the version `opts.fmi`.
pub fn fmu_files(model: &Model, sys: &System, opts: &FmuOptions) -> Result<FmuFiles, ExportError> {
    let code = super::c::generate(model, sys)?;
    let lay = layout(model, sys, opts, &code);
    Ok(match opts.fmi {
        FmiVersion::V2 => super::fmu2::files(model, code, &lay, opts),
        FmiVersion::V3 => super::fmu3::files(model, code, &lay, opts),
    })
}

/// The fixed-step stepper of the C code used by co-simulation.
pub(super) fn stepper(opts: &FmuOptions) -> &'static str {
    match opts.solver {
        CsSolver::Rk4 => "step_rk4",
        CsSolver::EulerImplicit => "step_euler_implicit",
    }
}

/// Write an FMU to `out` (a temporary file beside it, renamed at the end: a failure leaves
/// no partial FMU). Compiles the shared library unless `opts.sources_only`.
pub fn export_fmu(
    model: &Model,
    sys: &System,
    opts: &FmuOptions,
    out: &Path,
) -> Result<(), ExportError> {
    let files = fmu_files(model, sys, opts)?;
    let pf = files.code.prefix.clone();
    let build = tempfile::tempdir().map_err(|e| ExportError::io(out, e))?;
    let b = build.path();
    let w = |name: &str, text: &str| -> Result<PathBuf, ExportError> {
        let p = b.join(name);
        std::fs::write(&p, text).map_err(|e| ExportError::io(&p, e))?;
        Ok(p)
    };
    w(&format!("{pf}.h"), &files.code.header)?;
    let src = w(&format!("{pf}.c"), &files.code.source)?;
    let wrap = w(&files.wrapper_name, &files.wrapper)?;
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        (
            "modelDescription.xml".into(),
            files.description.clone().into_bytes(),
        ),
        (
            format!("sources/{pf}.h"),
            files.code.header.clone().into_bytes(),
        ),
        (
            format!("sources/{pf}.c"),
            files.code.source.clone().into_bytes(),
        ),
        (
            format!("sources/{}", files.wrapper_name),
            files.wrapper.clone().into_bytes(),
        ),
    ];
    if let Some(bd) = &files.build_description {
        entries.push((
            "sources/buildDescription.xml".into(),
            bd.clone().into_bytes(),
        ));
    }
    if let Some(f) = &opts.model_file {
        let bytes = std::fs::read(f).map_err(|e| ExportError::io(f, e))?;
        let name = f
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "model.toml".into());
        entries.push((format!("resources/{name}"), bytes));
    }
    if !opts.sources_only {
        let cc = opts
            .cc
            .clone()
            .or_else(|| std::env::var("CC").ok())
            .unwrap_or_else(|| "cc".into());
        let so = b.join(format!("{pf}.so"));
        let res = std::process::Command::new(&cc)
            .args(["-std=c99", "-O2", "-fPIC", "-shared", "-o"])
            .arg(&so)
            .arg(&wrap)
            .arg(&src)
            .arg("-lm")
            .output();
        let res = match res {
            Ok(r) => r,
            Err(e) => {
                return Err(ExportError::NoCompiler {
                    cc,
                    reason: e.to_string(),
                })
            }
        };
        if !res.status.success() {
            return Err(ExportError::Compile {
                cc,
                stderr: String::from_utf8_lossy(&res.stderr).into_owned(),
            });
        }
        let bytes = std::fs::read(&so).map_err(|e| ExportError::io(&so, e))?;
        let platform = match opts.fmi {
            FmiVersion::V2 => "linux64".to_string(),
            FmiVersion::V3 => format!("{}-linux", std::env::consts::ARCH),
        };
        entries.push((format!("binaries/{platform}/{pf}.so"), bytes));
    }
    // the archive
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        use std::io::Write as _;
        let mut zw = zip::ZipWriter::new(&mut buf);
        let o = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(zip::DateTime::default());
        for (name, bytes) in &entries {
            zw.start_file(name.as_str(), o)
                .map_err(|e| ExportError::io(out, std::io::Error::other(e)))?;
            zw.write_all(bytes).map_err(|e| ExportError::io(out, e))?;
        }
        zw.finish()
            .map_err(|e| ExportError::io(out, std::io::Error::other(e)))?;
    }
    write_atomic(out, buf.get_ref())
}
