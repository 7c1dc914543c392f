//! The model as written: names and strings with their places, before validation.
//!
//! The file reader ([`crate::model::read_model_str`]) fills a [`ModelSpec`]; so can Rust
//! code (see the builder methods) and component expansion ([`crate::components`]).
//! [`crate::model::build`] validates it into a [`crate::graph::Model`]. The errors of
//! reading and validating ([`ModelError`]) live here too, so that every stage from the
//! reader to the builder reports with the same type.
//!
//! This module sits below [`crate::components`] and [`crate::model`]: loading a model is
//! read (model) → expand components (components) → build (model), all on these types.

mod error;

pub use error::{ErrorKind, ModelError, SourceMap};

use crate::graph::{Loc, MonitorKind, SimSettings};

/// A value as written: a number (SI), a text (a quantity with unit or an expression),
/// or a list.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A plain number, taken as SI.
    Number(f64),
    /// A quantity with unit ("70 bar") or an expression ("K_p * 2").
    Text(String),
    /// A list of values.
    List(Vec<Spanned>),
    /// A boolean.
    Bool(bool),
}

/// A value with its place. `loc` points at the first character of the text (after the
/// opening quote), so offsets inside the text add to its column.
#[derive(Clone, Debug, PartialEq)]
pub struct Spanned {
    /// The value.
    pub value: Value,
    /// Where it was written.
    pub loc: Loc,
}

impl Spanned {
    /// A value without a place (for models built in code).
    pub fn new(value: Value) -> Self {
        Spanned {
            value,
            loc: Loc::default(),
        }
    }

    /// The place of byte `offset` within a text value on one line.
    pub fn loc_at(&self, offset: usize) -> Loc {
        let mut l = self.loc.clone();
        if l.line > 0 {
            if let Value::Text(s) = &self.value {
                l.col += s.get(..offset).map(|p| p.chars().count()).unwrap_or(offset);
            }
        }
        l
    }
}

impl From<f64> for Spanned {
    fn from(v: f64) -> Self {
        Spanned::new(Value::Number(v))
    }
}

impl From<&str> for Spanned {
    fn from(v: &str) -> Self {
        Spanned::new(Value::Text(v.to_string()))
    }
}

/// A named field of an element or block (`C = "1 uF"`).
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    /// Key.
    pub key: String,
    /// Where the key was written.
    pub key_loc: Loc,
    /// Value.
    pub value: Spanned,
}

/// A parameter declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSpec {
    /// Name.
    pub name: String,
    /// Value: number, quantity or expression of other parameters.
    pub value: Spanned,
    /// Description.
    pub description: String,
    /// Where the name was written.
    pub loc: Loc,
    /// Component instance this parameter belongs to (its name is then `instance.name`).
    pub component: Option<String>,
}

/// An element, a signal block or a component instance.
#[derive(Clone, Debug, PartialEq)]
pub struct ItemSpec {
    /// Name (unique among elements, blocks and components).
    pub name: String,
    /// Type name as written (`C`, `MSe`, `0`, `step`, `servovalve`, ...).
    pub type_name: String,
    /// Where the type was written.
    pub type_loc: Loc,
    /// Other fields.
    pub fields: Vec<Field>,
    /// Where the name was written.
    pub loc: Loc,
    /// Component instance this item came from.
    pub component: Option<String>,
}

impl ItemSpec {
    /// The field with this key.
    pub fn field(&self, key: &str) -> Option<&Field> {
        self.fields.iter().find(|f| f.key == key)
    }
}

/// A bond as written: `from -> to`, each `element` or `element.port`.
#[derive(Clone, Debug, PartialEq)]
pub struct BondSpec {
    /// Optional bond name.
    pub name: Option<String>,
    /// Power source end.
    pub from: String,
    /// Where the source end was written.
    pub from_loc: Loc,
    /// Power target end.
    pub to: String,
    /// Where the target end was written.
    pub to_loc: Loc,
}

/// An output column.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputSpec {
    /// Column name.
    pub name: String,
    /// Expression.
    pub value: Spanned,
    /// Where the name was written.
    pub loc: Loc,
}

/// A whole model as written.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelSpec {
    /// File the model came from (for messages).
    pub file: String,
    /// Model name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Parameters, in order.
    pub params: Vec<ParamSpec>,
    /// Bond-graph elements.
    pub elements: Vec<ItemSpec>,
    /// Component instances.
    pub components: Vec<ItemSpec>,
    /// Signal blocks.
    pub blocks: Vec<ItemSpec>,
    /// Bonds.
    pub bonds: Vec<BondSpec>,
    /// Outputs; when empty every state becomes an output.
    pub outputs: Vec<OutputSpec>,
    /// Simulation defaults.
    pub sim: SimSettings,
    /// Guard rails declared by components (warnings, not failures).
    pub monitors: Vec<MonitorSpec>,
    /// Parameter overrides (`--set NAME=VALUE`), applied after component expansion and
    /// validated like values written in the file.
    pub overrides: Vec<(String, String)>,
    /// What the file declares for use as a submodel by other files (`[ports]`, `[inputs]`,
    /// the units and ranges of its parameters, `[model] uses`); see docs/model-format.md.
    pub interface: Interface,
    /// Ranges of parameters (declared `min`/`max` of submodel parameters), checked when the
    /// model is built, after `--set` overrides.
    pub bounds: Vec<ParamBound>,
    /// The submodel instances inlined into this model, outermost first (the hierarchy).
    pub instances: Vec<InstanceSpec>,
}

/// What a model file declares for use as a component type by other files.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Interface {
    /// Power ports (`[ports]`).
    pub ports: Vec<PortSpec>,
    /// Signal inputs (`[inputs]`).
    pub inputs: Vec<SignalSpec>,
    /// Units and ranges declared for parameters (`[parameters]` entries with `unit`,
    /// `min` or `max`).
    pub params: Vec<ParamDecl>,
    /// Library folders searched for submodel types by name (`[model] uses`), as written
    /// (relative to the file).
    pub uses: Vec<String>,
}

/// A power port of a submodel: a name bound to an inner junction (or element, or a port
/// of an inner component).
#[derive(Clone, Debug, PartialEq)]
pub struct PortSpec {
    /// Port name (`A`).
    pub name: String,
    /// The inner end it stands for (`J_A`, `valve.A`).
    pub at: String,
    /// The port's domain as declared (`hydraulic`, `translation`, ...).
    pub domain: crate::graph::Domain,
    /// What it is.
    pub description: String,
    /// Where the port was declared.
    pub loc: Loc,
}

/// A signal input of a submodel: a name usable in its expressions, given by each instance.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalSpec {
    /// Name.
    pub name: String,
    /// Unit as written (documentation).
    pub unit: String,
    /// What it is.
    pub description: String,
    /// Value when an instance does not give one (and when the file is run on its own).
    pub default: Option<Spanned>,
    /// Where it was declared.
    pub loc: Loc,
}

/// The declared unit and range of a parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamDecl {
    /// Parameter name.
    pub name: String,
    /// Unit as written (`L/min`); an instance value with a unit must have its dimension.
    pub unit: Option<String>,
    /// Its dimension.
    pub dim: Option<crate::units::Dimension>,
    /// Least value allowed (SI).
    pub min: Option<f64>,
    /// Largest value allowed (SI).
    pub max: Option<f64>,
    /// Where it was declared.
    pub loc: Loc,
}

/// A range check of a (qualified) parameter, made when the model is built.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamBound {
    /// Qualified parameter name (`axis.valve.Q_N`).
    pub name: String,
    /// Least value allowed (SI).
    pub min: Option<f64>,
    /// Largest value allowed (SI).
    pub max: Option<f64>,
    /// Unit as declared, for messages.
    pub unit: String,
    /// Where the range was declared.
    pub loc: Loc,
}

/// A submodel instance of the hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct InstanceSpec {
    /// Qualified instance name (`axis.valve`).
    pub name: String,
    /// Type as written (`lib/prop_valve.toml`, `prop_valve`).
    pub type_name: String,
    /// The submodel file it was read from.
    pub file: String,
    /// Where the instance was declared.
    pub loc: Loc,
}

impl ModelSpec {
    /// An empty model with a name.
    pub fn new(name: impl Into<String>) -> Self {
        ModelSpec {
            name: name.into(),
            ..Default::default()
        }
    }

    /// Add a parameter.
    pub fn param(&mut self, name: &str, value: impl Into<Spanned>) -> &mut Self {
        self.params.push(ParamSpec {
            name: name.into(),
            value: value.into(),
            description: String::new(),
            loc: Loc::default(),
            component: None,
        });
        self
    }

    /// Add a component instance with its fields.
    pub fn component(
        &mut self,
        name: &str,
        type_name: &str,
        fields: &[(&str, Spanned)],
    ) -> &mut Self {
        self.components.push(item(name, type_name, fields));
        self
    }

    /// Add an element with its fields.
    pub fn element(
        &mut self,
        name: &str,
        type_name: &str,
        fields: &[(&str, Spanned)],
    ) -> &mut Self {
        self.elements.push(item(name, type_name, fields));
        self
    }

    /// Add a signal block with its fields.
    pub fn block(&mut self, name: &str, type_name: &str, fields: &[(&str, Spanned)]) -> &mut Self {
        self.blocks.push(item(name, type_name, fields));
        self
    }

    /// Add a bond `from -> to`.
    pub fn bond(&mut self, from: &str, to: &str) -> &mut Self {
        self.bonds.push(BondSpec {
            name: None,
            from: from.into(),
            from_loc: Loc::default(),
            to: to.into(),
            to_loc: Loc::default(),
        });
        self
    }

    /// Override a parameter (also one of a component instance, `valve.Q_N`); the value is
    /// a number, a quantity with unit or an expression, checked when the model is built.
    pub fn set(&mut self, name: &str, value: &str) -> &mut Self {
        self.overrides.push((name.to_string(), value.to_string()));
        self
    }

    /// Add an output column.
    pub fn output(&mut self, name: &str, expr: &str) -> &mut Self {
        self.outputs.push(OutputSpec {
            name: name.into(),
            value: expr.into(),
            loc: Loc::default(),
        });
        self
    }
}

fn item(name: &str, type_name: &str, fields: &[(&str, Spanned)]) -> ItemSpec {
    ItemSpec {
        name: name.into(),
        type_name: type_name.into(),
        type_loc: Loc::default(),
        fields: fields
            .iter()
            .map(|(k, v)| Field {
                key: (*k).into(),
                key_loc: Loc::default(),
                value: v.clone(),
            })
            .collect(),
        loc: Loc::default(),
        component: None,
    }
}

/// A monitor (guard rail) as written by a component: expressions as text, names
/// qualified. [`crate::model::build`] turns it into a [`crate::graph::Monitor`].
#[derive(Clone, Debug, PartialEq)]
pub struct MonitorSpec {
    /// Qualified name (`cyl.cavitation_A`).
    pub name: String,
    /// The watched quantity: an expression of the model.
    pub quantity: String,
    /// Which side of the limit is the trouble.
    pub kind: MonitorKind,
    /// The limit: an expression of the model (usually of parameters).
    pub limit: String,
    /// What it means, for the user.
    pub message: String,
    /// Where the declaring instance is.
    pub loc: Loc,
}
