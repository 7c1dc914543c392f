//! The component library.
//!
//! A component is one file: its ports, its parameters (with unit, default and
//! description), its signal inputs and outputs, its documentation with the equations, and
//! an `expand` function that turns one instance into bond-graph elements, signal blocks
//! and bonds of the [`ModelSpec`]. The single [`registry`] drives the model reader, the
//! `powerbond components` listing and docs/components.md.
//!
//! Names inside an instance are qualified by the instance name: the parameter `K_V` of
//! the instance `valve` is the model parameter `valve.K_V` (so `--set valve.K_V=...`
//! works), its inner element `PA` is `valve.PA`, and its outputs are signals such as
//! `valve.x_v`. A bond to a component port (`valve.A`) is bound to the inner element
//! the component declares for that port.

mod describe;
pub mod electrical;
pub mod hydraulic;
pub mod mechanical;
mod parts;
pub mod signal;
pub use describe::{describe, describe_named, listing};

use crate::graph::{Domain, Loc};
use crate::spec::{ErrorKind, Field, ItemSpec, ModelError, ModelSpec, ParamSpec, Spanned, Value};
use crate::units::{self, Dimension};
use std::collections::HashMap;

/// A power port of a component.
#[derive(Clone, Copy, Debug)]
pub struct PortDef {
    /// Port name (`A`, `P`, `rod`).
    pub name: &'static str,
    /// Physical domain.
    pub domain: Domain,
    /// What it is.
    pub description: &'static str,
}

/// A parameter of a component.
#[derive(Clone, Copy, Debug)]
pub struct ParamDef {
    /// Name (qualified by the instance name in the model).
    pub name: &'static str,
    /// Unit as written in documentation (SI), e.g. "m^3/s".
    pub unit: &'static str,
    /// Dimension, for checking values given with units.
    pub dim: Dimension,
    /// Default: a number with unit, or an expression of the component's other parameters
    /// (written with their bare names) and of the fluid's (`fluid.beta`). `None`: required.
    pub default: Option<&'static str>,
    /// What it is.
    pub description: &'static str,
}

/// A signal input or output of a component.
#[derive(Clone, Copy, Debug)]
pub struct SignalDef {
    /// Name.
    pub name: &'static str,
    /// Unit (SI).
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
}

/// A component type.
pub struct ComponentDef {
    /// Type name used in model files.
    pub type_name: &'static str,
    /// Domain folder (hydraulic, mechanical, signal, ...).
    pub category: &'static str,
    /// One line.
    pub summary: &'static str,
    /// Full help: equations, conventions, sources (Markdown).
    pub doc: &'static str,
    /// Power ports.
    pub ports: &'static [PortDef],
    /// Parameters.
    pub params: &'static [ParamDef],
    /// Signal inputs (expressions given in the instance).
    pub inputs: &'static [SignalDef],
    /// Signal outputs (available as `instance.name`).
    pub outputs: &'static [SignalDef],
    /// Whether the component uses a fluid instance (field `fluid`, default "fluid").
    pub uses_fluid: bool,
    /// Expansion into elements, blocks and bonds.
    pub expand: fn(&mut Expansion<'_>) -> Result<(), ModelError>,
}

/// Every component type, by category.
pub fn registry() -> Vec<&'static ComponentDef> {
    hydraulic::ALL
        .iter()
        .chain(signal::ALL)
        .chain(mechanical::ALL)
        .chain(electrical::ALL)
        .copied()
        .collect()
}

/// A component type by name.
pub fn find(type_name: &str) -> Option<&'static ComponentDef> {
    registry().into_iter().find(|c| c.type_name == type_name)
}

/// The state of expanding one instance.
pub struct Expansion<'a> {
    /// The instance name.
    pub name: String,
    def: &'static ComponentDef,
    spec: &'a mut ModelSpec,
    inputs: HashMap<String, Spanned>,
    ports: HashMap<String, String>,
    loc: Loc,
    fluid: String,
    given: Vec<String>,
}

impl<'a> Expansion<'a> {
    /// The qualified name of a local name (`valve` + `PA` = `valve.PA`).
    pub fn q(&self, local: &str) -> String {
        format!("{}.{local}", self.name)
    }

    /// The qualified name of a parameter of this instance (for use in expressions).
    pub fn p(&self, param: &str) -> String {
        self.q(param)
    }

    /// The qualified name of a fluid property (`fluid.beta`).
    pub fn fluid(&self, prop: &str) -> String {
        format!("{}.{prop}", self.fluid)
    }

    /// The expression given for a signal input, in parentheses, or an error naming it.
    pub fn input(&self, name: &str) -> Result<String, ModelError> {
        match self.inputs.get(name) {
            Some(Spanned {
                value: Value::Text(s),
                ..
            }) => Ok(format!("({s})")),
            Some(Spanned {
                value: Value::Number(x),
                ..
            }) => Ok(format!("({x:e})")),
            Some(v) => Err(ModelError::new(
                ErrorKind::Type,
                v.loc.clone(),
                format!(
                    "component '{}': input '{name}' must be an expression",
                    self.name
                ),
            )),
            None => Err(ModelError::new(
                ErrorKind::Missing,
                self.loc.clone(),
                format!(
                    "component '{}' ({}) needs its input '{name}'",
                    self.name, self.def.type_name
                ),
            )),
        }
    }

    /// True when the instance gives this parameter itself (not its default).
    pub fn given(&self, param: &str) -> bool {
        self.given.iter().any(|g| g == param)
    }

    /// The value given for an input as written (a list for list-valued inputs).
    pub fn raw_input(&self, name: &str) -> Option<&Spanned> {
        self.inputs.get(name)
    }

    /// Add an inner signal block with values as written (lists for tables).
    pub fn block_values(&mut self, local: &str, type_name: &str, fields: Vec<(&str, Spanned)>) {
        let mut it = self.item(local, type_name, &[]);
        it.fields = fields
            .into_iter()
            .map(|(k, v)| Field {
                key: k.into(),
                key_loc: self.loc.clone(),
                value: v,
            })
            .collect();
        self.spec.blocks.push(it);
    }

    /// True when a signal input was given.
    pub fn has_input(&self, name: &str) -> bool {
        self.inputs.contains_key(name)
    }

    fn item(&self, local: &str, type_name: &str, fields: &[(&str, String)]) -> ItemSpec {
        ItemSpec {
            name: self.q(local),
            type_name: type_name.into(),
            type_loc: self.loc.clone(),
            fields: fields
                .iter()
                .map(|(k, v)| Field {
                    key: (*k).into(),
                    key_loc: self.loc.clone(),
                    value: Spanned {
                        value: Value::Text(v.clone()),
                        loc: self.loc.clone(),
                    },
                })
                .collect(),
            loc: self.loc.clone(),
            component: Some(self.name.clone()),
        }
    }

    /// Add an inner element (`local` is qualified by the instance name).
    pub fn element(&mut self, local: &str, type_name: &str, fields: &[(&str, String)]) {
        let it = self.item(local, type_name, fields);
        self.spec.elements.push(it);
    }

    /// Add an inner signal block.
    pub fn block(&mut self, local: &str, type_name: &str, fields: &[(&str, String)]) {
        let it = self.item(local, type_name, fields);
        self.spec.blocks.push(it);
    }

    /// Add an output signal `instance.name = expr`.
    pub fn output(&mut self, name: &str, expr: &str) {
        self.block(name, "expression", &[("expr", expr.to_string())]);
    }

    /// Add a derived parameter `instance.name = expr`.
    pub fn derived(&mut self, name: &str, expr: &str) {
        self.spec.params.push(ParamSpec {
            name: self.q(name),
            value: Spanned {
                value: Value::Text(expr.to_string()),
                loc: self.loc.clone(),
            },
            description: String::new(),
            loc: self.loc.clone(),
            component: Some(self.name.clone()),
        });
    }

    /// Add a bond between two inner elements (local names, optionally with `.p1`/`.p2`).
    pub fn bond(&mut self, from: &str, to: &str) {
        self.spec.bonds.push(crate::spec::BondSpec {
            name: None,
            from: self.q(from),
            from_loc: self.loc.clone(),
            to: self.q(to),
            to_loc: self.loc.clone(),
        });
    }

    /// Bind a port of the component to an inner element (local name, optionally with a
    /// TF/GY port `.p1`/`.p2`).
    pub fn port(&mut self, port: &str, inner: &str) {
        self.ports.insert(port.to_string(), self.q(inner));
    }

    /// Declare a guard rail of this instance: a warning named `instance.local` when
    /// `quantity` is below (or above) `limit` at an output instant (both expressions of
    /// the model, qualified names; see [`crate::monitor`]).
    pub fn monitor(
        &mut self,
        local: &str,
        quantity: &str,
        kind: crate::graph::MonitorKind,
        limit: &str,
        message: &str,
    ) {
        self.spec.monitors.push(crate::spec::MonitorSpec {
            name: self.q(local),
            quantity: quantity.to_string(),
            kind,
            limit: limit.to_string(),
            message: message.to_string(),
            loc: self.loc.clone(),
        });
    }

    /// An error at the instance.
    pub fn error(&self, kind: ErrorKind, msg: impl Into<String>) -> ModelError {
        ModelError::new(kind, self.loc.clone(), msg)
    }
}

/// Qualify bare parameter names of a component default expression (`Q_N / sqrt(dP_N)`
/// -> `v.Q_N / sqrt(v.dP_N)`), and `fluid.` with the fluid instance name.
fn qualify(expr: &str, inst: &str, fluid: &str, params: &[ParamDef]) -> String {
    let mut out = String::with_capacity(expr.len() + 16);
    let b = expr.as_bytes();
    let mut i = 0;
    while i < b.len() {
        let c = b[i] as char;
        if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < b.len()
                && ((b[i] as char).is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'.')
            {
                i += 1;
            }
            let word = &expr[start..i];
            if let Some(rest) = word.strip_prefix("fluid.") {
                out.push_str(&format!("{fluid}.{rest}"));
            } else if params.iter().any(|p| p.name == word) {
                out.push_str(&format!("{inst}.{word}"));
            } else {
                out.push_str(word);
            }
        } else if c.is_ascii_digit() {
            // numbers, including exponents like 1e-12 (do not treat 'e' as a name)
            let start = i;
            while i < b.len()
                && ((b[i] as char).is_ascii_digit()
                    || b[i] == b'.'
                    || ((b[i] == b'e' || b[i] == b'E') && i + 1 < b.len())
                    || ((b[i] == b'-' || b[i] == b'+')
                        && i > start
                        && (b[i - 1] == b'e' || b[i - 1] == b'E')))
            {
                i += 1;
            }
            out.push_str(&expr[start..i]);
        } else {
            let ch = expr[i..].chars().next().unwrap_or(' ');
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

/// Expand every component instance of `spec` into elements, blocks and bonds.
pub fn expand_all(spec: &mut ModelSpec) -> Result<(), ModelError> {
    expand_within(spec, None, &mut None)
}

/// [`expand_all`] under a wall-clock deadline: when it has passed (looked at every 256
/// instances), expansion stops with the error in `stopped` and `Ok` (the caller reports it).
pub(crate) fn expand_within(
    spec: &mut ModelSpec,
    deadline: Option<&crate::clock::Deadline>,
    stopped: &mut Option<crate::clock::WallClockStop>,
) -> Result<(), ModelError> {
    let instances = std::mem::take(&mut spec.components);
    let mut port_map: HashMap<String, String> = HashMap::new();
    let names: Vec<String> = instances.iter().map(|i| i.name.clone()).collect();
    for (k, inst) in instances.iter().enumerate() {
        if let Err(e) = crate::clock::tick(
            deadline,
            k,
            256,
            "building the model: expanding the components",
        ) {
            *stopped = Some(e);
            return Ok(());
        }
        let mut loc = inst.type_loc.clone();
        if loc.file.is_empty() {
            loc.file = spec.file.clone();
        }
        let mut iloc = inst.loc.clone();
        if iloc.file.is_empty() {
            iloc.file = spec.file.clone();
        }
        let Some(def) = find(&inst.type_name) else {
            let known: Vec<&str> = registry().iter().map(|c| c.type_name).collect();
            return Err(ModelError::new(
                ErrorKind::UnknownType,
                loc,
                format!(
                    "unknown component type '{}' for '{}' (known: {})",
                    inst.type_name,
                    inst.name,
                    known.join(", ")
                ),
            ));
        };
        // a dotted name is an instance inside a submodel (qualified by the reader)
        if (inst.name.contains('.') && inst.component.is_none())
            || spec.elements.iter().any(|e| e.name == inst.name)
        {
            return Err(ModelError::new(
                ErrorKind::Duplicate,
                iloc,
                format!("the component name '{}' is taken or not valid", inst.name),
            ));
        }
        // Fields: parameters, inputs, `fluid`, `description`.
        let mut given: HashMap<&str, &Field> = HashMap::new();
        let mut fluid = "fluid".to_string();
        let mut inputs = HashMap::new();
        for f in &inst.fields {
            if f.key == "description" {
                continue;
            }
            if f.key == "fluid" && def.uses_fluid {
                if let Value::Text(s) = &f.value.value {
                    fluid = s.clone();
                    continue;
                }
            }
            if def.inputs.iter().any(|i| i.name == f.key) {
                inputs.insert(f.key.clone(), f.value.clone());
                continue;
            }
            if def.params.iter().any(|p| p.name == f.key) {
                given.insert(f.key.as_str(), f);
                continue;
            }
            let mut expected: Vec<&str> = def.params.iter().map(|p| p.name).collect();
            expected.extend(def.inputs.iter().map(|i| i.name));
            if def.uses_fluid {
                expected.push("fluid");
            }
            let mut kl = f.key_loc.clone();
            if kl.file.is_empty() {
                kl.file = spec.file.clone();
            }
            return Err(ModelError::new(
                ErrorKind::UnknownKey,
                kl,
                format!(
                    "component '{}' ({}) has no parameter or input '{}' (expected one of: {})",
                    inst.name,
                    def.type_name,
                    f.key,
                    expected.join(", ")
                ),
            ));
        }
        if def.uses_fluid && !names.contains(&fluid) {
            return Err(ModelError::new(
                ErrorKind::UnknownName,
                iloc,
                format!(
                    "component '{}' ({}) uses the fluid '{fluid}', which is not declared: add [components.{fluid}] with type = \"fluid\"",
                    inst.name, def.type_name
                ),
            ));
        }
        for p in def.params {
            let value = match given.get(p.name) {
                Some(f) => {
                    let mut v = f.value.clone();
                    if v.loc.file.is_empty() {
                        v.loc.file = spec.file.clone();
                    }
                    if let Value::Text(s) = &v.value {
                        // A number with a unit: check the dimension now, naming the field.
                        if let Ok(q) = units::parse_quantity(s.trim()) {
                            // A bare number (no unit) is taken as SI.
                            let bare =
                                q.dim == Dimension::NONE && !s.trim().contains(char::is_whitespace);
                            if q.dim != p.dim && !bare {
                                return Err(ModelError::new(
                                    ErrorKind::Unit,
                                    v.loc.clone(),
                                    format!(
                                        "component '{}', parameter '{}': '{s}' is {}, expected {}",
                                        inst.name,
                                        p.name,
                                        q.dim.describe(),
                                        p.dim.describe(),
                                    ),
                                ));
                            }
                        }
                    }
                    v
                }
                None => match p.default {
                    Some(d) => Spanned {
                        value: Value::Text(qualify(d, &inst.name, &fluid, def.params)),
                        loc: iloc.clone(),
                    },
                    None => {
                        return Err(ModelError::new(
                            ErrorKind::Missing,
                            iloc,
                            format!(
                                "component '{}' ({}) needs the parameter '{}' ({}, {})",
                                inst.name, def.type_name, p.name, p.unit, p.description
                            ),
                        ))
                    }
                },
            };
            spec.params.push(ParamSpec {
                name: format!("{}.{}", inst.name, p.name),
                value,
                description: p.description.to_string(),
                loc: iloc.clone(),
                component: Some(inst.name.clone()),
            });
        }
        let mut ex = Expansion {
            name: inst.name.clone(),
            def,
            spec,
            inputs,
            ports: HashMap::new(),
            loc: iloc.clone(),
            fluid,
            given: Vec::new(),
        };
        ex.given = given.keys().map(|k| k.to_string()).collect();
        (def.expand)(&mut ex)?;
        for (port, inner) in ex.ports {
            port_map.insert(format!("{}.{port}", inst.name), inner);
        }
        for p in def.ports {
            let key = format!("{}.{}", inst.name, p.name);
            if !port_map.contains_key(&key) {
                return Err(ModelError::new(
                    ErrorKind::Port,
                    iloc.clone(),
                    format!(
                        "internal: component {} did not bind port {}",
                        def.type_name, p.name
                    ),
                ));
            }
        }
    }
    // Bonds to component ports go to the bound inner elements.
    let elements: std::collections::HashSet<String> =
        spec.elements.iter().map(|e| e.name.clone()).collect();
    let is_inner = |end: &str| {
        elements.contains(end)
            || end
                .rsplit_once('.')
                .is_some_and(|(e, p)| elements.contains(e) && matches!(p, "p1" | "p2" | "p"))
    };
    for b in spec.bonds.iter_mut() {
        for (end, loc) in [(&mut b.from, &b.from_loc), (&mut b.to, &b.to_loc)] {
            if is_inner(end.trim()) {
                continue;
            }
            if let Some(inner) = port_map.get(end.trim()) {
                *end = inner.clone();
            } else if let Some((inst, port)) = end.trim().rsplit_once('.') {
                if names.iter().any(|n| n == inst) {
                    let def = instances
                        .iter()
                        .find(|i| i.name == inst)
                        .and_then(|i| find(&i.type_name));
                    let ports: Vec<&str> = def
                        .map(|d| d.ports.iter().map(|p| p.name).collect())
                        .unwrap_or_default();
                    let mut l = loc.clone();
                    if l.file.is_empty() {
                        l.file = spec.file.clone();
                    }
                    return Err(ModelError::new(
                        ErrorKind::Port,
                        l,
                        format!(
                            "component '{inst}' has no port '{port}' (its ports: {})",
                            ports.join(", ")
                        ),
                    ));
                }
            } else if names.iter().any(|n| n == end.trim()) {
                let mut l = loc.clone();
                if l.file.is_empty() {
                    l.file = spec.file.clone();
                }
                return Err(ModelError::new(
                    ErrorKind::Port,
                    l,
                    format!(
                        "bond to component '{}' must name one of its ports ('{}.PORT')",
                        end.trim(),
                        end.trim()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The component catalogue as Markdown: an index table, then per component its summary,
/// documentation with the equations, ports, parameters (unit, default, description) and
/// signal inputs and outputs. This is the text of docs/components.md, written by
/// `powerbond components --markdown`; a test compares the two.
pub fn catalogue_markdown() -> String {
    let cell = |t: &str| t.replace('|', "\\|").replace('\n', " ");
    let reg = registry();
    let mut s = String::new();
    s.push_str("# Component catalogue\n\n");
    s.push_str(
        "<!-- Generated from the component registry (crates/powerbond/src/components) by\n     \
         `powerbond components --markdown > docs/components.md`; do not edit by hand. -->\n\n",
    );
    s.push_str(
        "Components are declared in a model's `[components]` table, one instance per line:\n\
         `valve = { type = \"servovalve\", u = \"u_cmd\", Q_N = \"38 L/min\" }`. A parameter \
         left out takes its default; the parameter `Q_N` of the instance `valve` is the model \
         parameter `valve.Q_N` (so `--set valve.Q_N=40 L/min` works). Bonds attach to a \
         port as `instance.PORT` (`\"valve.A -> cyl.A\"`), signal outputs are read as \
         `instance.NAME` (`cyl.x`). See docs/model-format.md for the file format and \
         `powerbond components NAME` for the same text in a terminal.\n\n",
    );
    s.push_str("| Component | Category | Summary |\n|---|---|---|\n");
    for c in &reg {
        s.push_str(&format!(
            "| [`{0}`](#{0}) | {1} | {2} |\n",
            c.type_name,
            c.category,
            cell(c.summary)
        ));
    }
    for c in &reg {
        s.push_str(&format!(
            "\n## {}\n\n*{}* — {}\n\n{}\n",
            c.type_name,
            c.category,
            c.summary,
            c.doc.trim_end()
        ));
        if !c.ports.is_empty() {
            s.push_str("\n**Ports**\n\n| Port | Domain | Description |\n|---|---|---|\n");
            for p in c.ports {
                s.push_str(&format!(
                    "| `{}` | {} | {} |\n",
                    p.name,
                    p.domain.name(),
                    cell(p.description)
                ));
            }
        }
        if !c.params.is_empty() {
            s.push_str(
                "\n**Parameters**\n\n| Name | Unit | Default | Description |\n|---|---|---|---|\n",
            );
            for p in c.params {
                s.push_str(&format!(
                    "| `{}` | {} | {} | {} |\n",
                    p.name,
                    if p.unit.is_empty() { "1" } else { p.unit },
                    match p.default {
                        Some(d) => format!("`{}`", cell(d)),
                        None => "(required)".to_string(),
                    },
                    cell(p.description)
                ));
            }
        }
        for (title, list) in [("Signal inputs", c.inputs), ("Signal outputs", c.outputs)] {
            if !list.is_empty() {
                s.push_str(&format!(
                    "\n**{title}**\n\n| Name | Unit | Description |\n|---|---|---|\n"
                ));
                for i in list {
                    s.push_str(&format!(
                        "| `{}` | {} | {} |\n",
                        i.name,
                        if i.unit.is_empty() { "1" } else { i.unit },
                        cell(i.description)
                    ));
                }
            }
        }
        if c.uses_fluid {
            s.push_str(
                "\nUses the fluid named by its field `fluid` (default: the instance `fluid`).\n",
            );
        }
    }
    s
}
