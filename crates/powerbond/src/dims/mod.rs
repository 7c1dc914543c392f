//! Dimension checking of every law, signal and output of a model.
//!
//! [`check`] runs at the end of [`crate::model::build`]: it infers the physical dimension
//! of every expression of the (expanded) model and rejects one whose parts do not agree,
//! or whose result is not the dimension its place requires, with the place
//! (`file:line:col` of the offending operator or argument), the element, block or output
//! and the two dimensions. The rules (docs/model-format.md, "Dimension checks of
//! expressions"):
//!
//! - a number with a unit (`70[bar]`) has the unit's dimension; a number without one is
//!   dimensionless, except `0`, which agrees with anything in a sum, a comparison, `min`,
//!   `max`, `clamp` or an `if` branch; `pi` is dimensionless, `t` is a time;
//! - a parameter has the dimension of its unit (`"70 bar"`), or of its expression; a
//!   parameter that is a plain number (`m = 2.0`, SI of an unrecorded dimension) is
//!   *free*: it adopts the dimension its place needs, and a product with it is free too;
//! - a port quantity has its domain's dimension: effort `e`, flow `f`, displacement `q`,
//!   momentum `p` (a domain that is not declared or `signal`: free);
//! - a signal block's output has the dimension of what feeds it (a `gain` multiplies by
//!   its `k`, an `integrator` by a time, a `table` is free);
//! - `+ - min max clamp atan2 sroot`, comparisons and `if` branches need agreeing
//!   arguments; `sin cos tan exp ln log log10` and their inverses and hyperbolic forms
//!   need a dimensionless argument; `sqrt` and `sroot` halve the exponents, `x^k` and
//!   `pow(x, k)` multiply them by a constant `k` (a multiple of 1/12) and need `k`
//!   dimensionless; `abs` keeps, `sign` and `step` give dimensionless results;
//! - the escape for empirical laws is `cast(x, 1[unit])`: the value of `x` with the
//!   dimension of the second argument (whose value is not used).
//!
//! A whole field that is only a number (`R = 1.5`, `"2e-3"`) is in SI units of whatever
//! the field expects, as before.

mod infer;

pub use infer::{infer, is_plain_number, DimError, Inferred};

use crate::graph::{Domain, Loc, Model};
use crate::spec::{ErrorKind, ModelError, Spanned, Value};
use crate::spec::{ItemSpec, ModelSpec};
use crate::units::{self, Dimension};
use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt;

/// Exponent denominator: exponents are multiples of 1/12 (square, cube, fourth roots).
const DEN: i32 = 12;

/// A dimension with rational exponents (multiples of 1/12), or free (unknown: a plain
/// number in SI units, which adopts whatever dimension its place needs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Dim {
    /// Unknown dimension (a plain-number parameter, an undeclared domain).
    Free,
    /// Exponents of m, kg, s, A, K, mol, cd, times 12.
    Known([i32; 7]),
}

impl From<Dimension> for Dim {
    fn from(d: Dimension) -> Dim {
        let mut e = [0; 7];
        for (k, x) in d.exps.iter().enumerate() {
            e[k] = i32::from(*x) * DEN;
        }
        Dim::Known(e)
    }
}

impl Dim {
    /// Dimensionless.
    pub const NONE: Dim = Dim::Known([0; 7]);

    /// Whether this is dimensionless (a free dimension is not).
    pub fn is_none(self) -> bool {
        self == Dim::NONE
    }

    fn zip(self, o: Dim, f: impl Fn(i32, i32) -> i32) -> Dim {
        match (self, o) {
            (Dim::Known(a), Dim::Known(b)) => {
                let mut e = [0; 7];
                for k in 0..7 {
                    e[k] = f(a[k], b[k]);
                }
                Dim::Known(e)
            }
            _ => Dim::Free,
        }
    }

    /// Product.
    #[allow(clippy::should_implement_trait)]
    pub fn mul(self, o: Dim) -> Dim {
        self.zip(o, |a, b| a.saturating_add(b))
    }

    /// Quotient.
    #[allow(clippy::should_implement_trait)]
    pub fn div(self, o: Dim) -> Dim {
        self.zip(o, |a, b| a.saturating_sub(b))
    }

    /// The `n`-th root, None when an exponent would be finer than 1/12.
    pub fn root(self, n: i32) -> Option<Dim> {
        match self {
            Dim::Free => Some(Dim::Free),
            Dim::Known(e) => {
                let mut r = [0; 7];
                for k in 0..7 {
                    if e[k] % n != 0 {
                        return None;
                    }
                    r[k] = e[k] / n;
                }
                Some(Dim::Known(r))
            }
        }
    }

    /// The power `k` (a multiple of 1/12 unless the dimension is free or none), None
    /// otherwise.
    pub fn powf(self, k: f64) -> Option<Dim> {
        match self {
            Dim::Free => Some(Dim::Free),
            Dim::Known(e) => {
                let k12 = k * f64::from(DEN);
                if !k.is_finite() || (k12 - k12.round()).abs() > 1e-9 * k12.abs().max(1.0) {
                    return if self.is_none() { Some(self) } else { None };
                }
                let k12 = k12.round() as i64;
                let mut r = [0; 7];
                for j in 0..7 {
                    let x = i64::from(e[j]) * k12;
                    if x % i64::from(DEN) != 0 {
                        return None;
                    }
                    r[j] = i32::try_from(x / i64::from(DEN)).ok()?;
                }
                Some(Dim::Known(r))
            }
        }
    }

    /// The SI dimension, when every exponent is an integer that fits.
    pub fn to_dimension(self) -> Option<Dimension> {
        match self {
            Dim::Free => None,
            Dim::Known(e) => {
                let mut d = [0i8; 7];
                for k in 0..7 {
                    if e[k] % DEN != 0 {
                        return None;
                    }
                    d[k] = i8::try_from(e[k] / DEN).ok()?;
                }
                Some(Dimension { exps: d })
            }
        }
    }

    /// Description for messages: `"pressure (Pa)"`, `"kg^(1/2) m^(-1/2)"`, `"dimensionless"`.
    pub fn describe(self) -> String {
        match self {
            Dim::Free => "a plain number (dimension not recorded)".into(),
            d if d.is_none() => "dimensionless (1)".into(),
            d => match d.to_dimension() {
                Some(x) => x.describe(),
                None => d.to_string(),
            },
        }
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Dim::Free => f.write_str("?"),
            Dim::Known(e) => {
                const SYM: [&str; 7] = ["m", "kg", "s", "A", "K", "mol", "cd"];
                let mut parts = Vec::new();
                for (k, &x) in e.iter().enumerate() {
                    if x == 0 {
                        continue;
                    }
                    let g = gcd(x.abs(), DEN);
                    let (n, d) = (x / g, DEN / g);
                    parts.push(match (n, d) {
                        (1, 1) => SYM[k].to_string(),
                        (n, 1) => format!("{}^{n}", SYM[k]),
                        (n, d) => format!("{}^({n}/{d})", SYM[k]),
                    });
                }
                if parts.is_empty() {
                    f.write_str("1")
                } else {
                    f.write_str(&parts.join(" "))
                }
            }
        }
    }
}

fn gcd(a: i32, b: i32) -> i32 {
    if b == 0 {
        a.max(1)
    } else {
        gcd(b, a % b)
    }
}

/// What [`check`] looked at.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DimsReport {
    /// Expressions checked: parameters, element fields, signal block fields, outputs and
    /// monitors written as expressions (not as plain numbers or quantities).
    pub checked: usize,
    /// Of those, the ones whose dimension was fully known (no free parameter in them).
    pub known: usize,
    /// Element laws and values checked against the dimension their port requires.
    pub laws: usize,
}

/// The dimensions of a domain: effort, flow, displacement, momentum; None for a signal
/// or an undeclared domain.
pub fn port_dims(d: Option<Domain>) -> Option<[Dim; 4]> {
    d.and_then(|d| d.dimensions())
        .map(|a| [a[0].into(), a[1].into(), a[2].into(), a[3].into()])
}

struct Checker<'a> {
    spec: &'a ModelSpec,
    model: &'a Model,
    params: HashMap<&'a str, usize>,
    blocks: HashMap<&'a str, usize>,
    quantities: HashMap<String, Dim>,
    memo: RefCell<HashMap<String, Dim>>,
    busy: RefCell<Vec<String>>,
    error: RefCell<Option<ModelError>>,
    report: RefCell<DimsReport>,
}

fn text(v: &Spanned) -> Option<&str> {
    match &v.value {
        Value::Text(s) => Some(s.as_str()),
        _ => None,
    }
}

impl<'a> Checker<'a> {
    fn loc(&self, l: &Loc) -> Loc {
        let mut l = l.clone();
        if l.file.is_empty() {
            l.file = self.spec.file.clone();
        }
        l
    }

    fn fail(&self, e: ModelError) {
        let mut slot = self.error.borrow_mut();
        if slot.is_none() {
            *slot = Some(e);
        }
    }

    fn take_error(&self) -> Result<(), ModelError> {
        match self.error.borrow_mut().take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// The dimension of a name of the model (None: not a model name).
    fn name(&self, n: &str, locals: &[(&str, Dim)]) -> Option<Dim> {
        if let Some((_, d)) = locals.iter().find(|(l, _)| *l == n) {
            return Some(*d);
        }
        if let Some(d) = self.memo.borrow().get(n) {
            return Some(*d);
        }
        if let Some(&i) = self.params.get(n) {
            return Some(self.lazy(n, |c| c.param_dim(i)));
        }
        if let Some(&i) = self.blocks.get(n) {
            return Some(self.lazy(n, |c| c.block_dim(i)));
        }
        if let Some(d) = self.quantities.get(n) {
            return Some(*d);
        }
        // Time and pi (unless the model defines the name), else a name of the model this
        // check does not type (a block's inner state): free.
        if matches!(n, "t" | "time" | "pi") {
            None
        } else {
            Some(Dim::Free)
        }
    }

    /// Compute a parameter's or block's dimension once (free while it is being computed,
    /// which only a cycle through an integrator can cause).
    fn lazy(&self, key: &str, f: impl Fn(&Self) -> Result<Dim, ModelError>) -> Dim {
        if self.busy.borrow().iter().any(|b| b == key) {
            return Dim::Free;
        }
        self.busy.borrow_mut().push(key.to_string());
        let d = match f(self) {
            Ok(d) => d,
            Err(e) => {
                self.fail(e);
                Dim::Free
            }
        };
        self.busy.borrow_mut().retain(|b| b != key);
        self.memo.borrow_mut().insert(key.to_string(), d);
        d
    }

    /// Infer one value; `expected` is what its place requires. `what` names the place.
    fn value(
        &self,
        v: &Spanned,
        locals: &[(&str, Dim)],
        expected: Option<Dim>,
        what: &str,
    ) -> Result<Dim, ModelError> {
        // A plain number is SI of whatever its place needs (free where nothing is needed:
        // a component input such as `r = "0.1"` is SI of the input's unit).
        let s = match &v.value {
            Value::Number(_) => return Ok(expected.unwrap_or(Dim::Free)),
            Value::Text(s) => s.as_str(),
            _ => return Ok(Dim::Free),
        };
        if is_plain_number(s) {
            return Ok(expected.unwrap_or(Dim::Free));
        }
        let env = |n: &str| self.name(n, locals);
        let (d, saw_free) = match infer(s, &env) {
            // Arithmetic of plain numbers is SI of the field; 0 fits any field.
            Ok(Some(i)) if i.zero => return Ok(expected.unwrap_or(Dim::Free)),
            Ok(Some(i)) if i.number => return Ok(expected.unwrap_or(Dim::Free)),
            Ok(Some(i)) => (i.dim, i.free),
            Ok(None) => {
                // A quantity such as "70 bar" (the reader has checked it against the field).
                let d = match units::parse_quantity(s.trim()) {
                    Ok(q) if q.dim.is_dimensionless() => return Ok(expected.unwrap_or(Dim::NONE)),
                    Ok(q) => Dim::from(q.dim),
                    Err(_) => return Ok(Dim::Free),
                };
                if let Some(exp) = expected.filter(|e| *e != Dim::Free && *e != d) {
                    return Err(ModelError::new(
                        ErrorKind::Unit,
                        self.loc(&v.loc),
                        format!(
                            "{what}: '{}' is {}, expected {}",
                            s.trim(),
                            d.describe(),
                            exp.describe()
                        ),
                    ));
                }
                return Ok(d);
            }
            Err(e) => {
                return Err(ModelError::new(
                    ErrorKind::Unit,
                    self.loc(&v.loc_at(e.offset)),
                    format!("{what}: {}", e.message),
                ))
            }
        };
        self.take_error()?;
        {
            let mut r = self.report.borrow_mut();
            r.checked += 1;
            if d != Dim::Free && !saw_free {
                r.known += 1;
            }
        }
        if let (Some(exp), Dim::Known(_)) = (expected, d) {
            if exp != Dim::Free && exp != d {
                return Err(ModelError::new(
                    ErrorKind::Unit,
                    self.loc(&v.loc),
                    format!(
                        "{what}: '{}' is {}, expected {}",
                        s.trim(),
                        d.describe(),
                        exp.describe()
                    ),
                ));
            }
        }
        Ok(d)
    }

    fn param_dim(&self, i: usize) -> Result<Dim, ModelError> {
        let p = &self.spec.params[i];
        // A plain number: SI of an unrecorded dimension.
        let plain = match &p.value.value {
            Value::Number(_) => true,
            Value::Text(s) => {
                is_plain_number(s)
                    || infer(s, &|n| self.name(n, &[])).is_ok_and(|i| i.is_some_and(|i| i.number))
            }
            _ => false,
        };
        if plain {
            return Ok(Dim::Free);
        }
        self.value(&p.value, &[], None, &format!("parameter '{}'", p.name))
    }

    fn field_dim(
        &self,
        it: &ItemSpec,
        key: &str,
        expected: Option<Dim>,
        what: &str,
    ) -> Result<Option<Dim>, ModelError> {
        match it.field(key) {
            Some(f) => Ok(Some(self.value(
                &f.value,
                &[],
                expected,
                &format!("{what} '{}', field '{key}'", it.name),
            )?)),
            None => Ok(None),
        }
    }

    /// The output dimension of signal block `i`, checking its fields.
    fn block_dim(&self, i: usize) -> Result<Dim, ModelError> {
        let b = &self.spec.blocks[i];
        let what = "signal";
        let time: Dim = Dimension::TIME.into();
        let freq: Dim = Dimension::FREQUENCY.into();
        let f = |k: &str, e: Option<Dim>| self.field_dim(b, k, e, what);
        let one = |k: &str| -> Result<Dim, ModelError> { Ok(f(k, None)?.unwrap_or(Dim::NONE)) };
        // A gain-like factor: a plain number is dimensionless.
        let coef = |k: &str| -> Result<Dim, ModelError> {
            match b.field(k) {
                Some(fl) if matches!(&fl.value.value, Value::Number(_)) => Ok(Dim::NONE),
                Some(fl) if text(&fl.value).is_some_and(is_plain_number) => Ok(Dim::NONE),
                _ => Ok(f(k, None)?.unwrap_or(Dim::NONE)),
            }
        };
        // Fields that must agree with `d` (the output).
        let agree_all = |d: Dim, keys: &[&str]| -> Result<Dim, ModelError> {
            let mut d = d;
            for k in keys {
                if let Some(x) = f(k, if d == Dim::Free { None } else { Some(d) })? {
                    if d == Dim::Free {
                        d = x;
                    }
                }
            }
            Ok(d)
        };
        let list = |k: &str| -> Vec<Spanned> {
            match b.field(k).map(|f| &f.value.value) {
                Some(Value::List(v)) => v.clone(),
                Some(Value::Text(_)) | Some(Value::Number(_)) => b
                    .field(k)
                    .map(|f| vec![f.value.clone()])
                    .unwrap_or_default(),
                _ => Vec::new(),
            }
        };
        let elem = |v: &Spanned, exp: Option<Dim>| {
            self.value(v, &[], exp, &format!("signal '{}'", b.name))
        };
        Ok(match b.type_name.as_str() {
            "constant" => one("value")?,
            "gain" => one("input")?.mul(coef("k")?),
            "sum" => {
                let mut d = Dim::Free;
                for v in list("inputs") {
                    let x = elem(&v, if d == Dim::Free { None } else { Some(d) })?;
                    if d == Dim::Free {
                        d = x;
                    }
                }
                d
            }
            "product" => {
                let mut d = Dim::NONE;
                for v in list("inputs") {
                    d = d.mul(elem(&v, None)?);
                }
                d
            }
            "integrator" => {
                let d = one("input")?.mul(coef("k")?).mul(time);
                agree_all(d, &["x0"])?
            }
            "first_order" => {
                f("tau", Some(time))?;
                let d = one("input")?.mul(coef("k")?);
                agree_all(d, &["x0"])?
            }
            "second_order" => {
                f("omega", Some(freq))?;
                f("frequency", Some(freq))?;
                f("zeta", Some(Dim::NONE))?;
                let d = one("input")?.mul(coef("k")?);
                f("dx0", Some(d.div(time)))?;
                agree_all(d, &["x0"])?
            }
            "transfer_function" => {
                let num = list("num");
                let den = list("den");
                let last = |v: &[Spanned]| -> Result<Dim, ModelError> {
                    match v.last() {
                        Some(x) => elem(x, Some(Dim::NONE)),
                        None => Ok(Dim::NONE),
                    }
                };
                one("input")?.mul(last(&num)?).div(last(&den)?)
            }
            "limiter" => agree_all(one("input")?, &["min", "max"])?,
            "step" => {
                f("t0", Some(time))?;
                agree_all(Dim::Free, &["before", "after", "amplitude"])?
            }
            "ramp" => {
                f("t0", Some(time))?;
                let d = f("slope", None)?.unwrap_or(Dim::NONE).mul(time);
                agree_all(d, &["offset"])?
            }
            "sine" => {
                f("frequency", Some(freq))?;
                f("omega", Some(freq))?;
                f("phase", Some(Dim::NONE))?;
                agree_all(Dim::Free, &["amplitude", "offset"])?
            }
            "chirp" => {
                for k in ["f0", "f1"] {
                    f(k, Some(freq))?;
                }
                f("duration", Some(time))?;
                agree_all(Dim::Free, &["amplitude", "offset"])?
            }
            "table" => {
                f("input", None)?;
                Dim::Free
            }
            "expression" => one("expr")?,
            _ => Dim::Free,
        })
    }
}

/// A field of an element: its key, the dimension it needs, its local names.
type FieldRule<'a> = (&'a str, Option<Dim>, Vec<(&'a str, Dim)>);

fn kind(t: &str) -> &'static str {
    match t {
        "Se" | "MSe" => "Se",
        "Sf" | "MSf" => "Sf",
        "C" | "MC" => "C",
        "I" | "MI" => "I",
        "R" | "MR" => "R",
        "TF" | "MTF" => "TF",
        "GY" | "MGY" => "GY",
        "CF" | "C-field" | "Cfield" => "CF",
        "IF" | "I-field" | "Ifield" => "IF",
        _ => "J",
    }
}

/// Check the dimensions of every expression of a built model: `spec` is the model as
/// written with its components expanded (what [`crate::model::build`] validated into
/// `model`). Returns what was checked.
pub fn check(spec: &ModelSpec, model: &Model) -> Result<DimsReport, ModelError> {
    const E: usize = 0;
    const F: usize = 1;
    const Q: usize = 2;
    const P: usize = 3;
    let mut quantities = HashMap::new();
    let free4 = [Dim::Free; 4];
    for el in &model.elements {
        let d0 = port_dims(el.domains.first().copied().flatten()).unwrap_or(free4);
        let n = &el.name;
        if el.kind.field().is_some() {
            // a storage field: e_k, f_k and the stored quantity of each port k
            let q = if el.kind.type_name() == "CF" {
                ("q", Q)
            } else {
                ("p", P)
            };
            for (k, d) in el.domains.iter().enumerate() {
                let d = port_dims(*d).unwrap_or(free4);
                quantities.insert(format!("{n}.e{}", k + 1), d[E]);
                quantities.insert(format!("{n}.f{}", k + 1), d[F]);
                quantities.insert(format!("{n}.{}{}", q.0, k + 1), d[q.1]);
            }
        } else if el.domains.len() == 2 {
            let d1 = port_dims(el.domains[1]).unwrap_or(free4);
            for (k, d) in [(1, d0), (2, d1)] {
                quantities.insert(format!("{n}.e{k}"), d[E]);
                quantities.insert(format!("{n}.f{k}"), d[F]);
            }
        } else {
            quantities.insert(format!("{n}.e"), d0[E]);
            quantities.insert(format!("{n}.f"), d0[F]);
            quantities.insert(format!("{n}.q"), d0[Q]);
            quantities.insert(format!("{n}.p"), d0[P]);
        }
    }
    for (it, el) in spec.elements.iter().zip(&model.elements) {
        let d0 = port_dims(el.domains.first().copied().flatten()).unwrap_or(free4);
        let st = match kind(&it.type_name) {
            "C" if it.field("capacitance").is_some() => Some(d0[E]),
            "C" => Some(d0[Q]),
            "I" if it.field("inertance").is_some() => Some(d0[F]),
            "I" => Some(d0[P]),
            _ => None,
        };
        if let Some(s) = st {
            quantities.insert(format!("{}.state", it.name), s);
        }
    }
    for b in &model.bonds {
        let end = |el: usize, port: usize| {
            model.elements[el]
                .domains
                .get(port)
                .or(model.elements[el].domains.first())
                .copied()
                .flatten()
        };
        let d = end(b.from, b.from_port).or(end(b.to, b.to_port));
        let d = port_dims(d).unwrap_or(free4);
        quantities.insert(format!("{}.e", b.name), d[E]);
        quantities.insert(format!("{}.f", b.name), d[F]);
    }
    let c = Checker {
        spec,
        model,
        params: spec
            .params
            .iter()
            .enumerate()
            .map(|(i, p)| (p.name.as_str(), i))
            .collect(),
        blocks: spec
            .blocks
            .iter()
            .enumerate()
            .map(|(i, b)| (b.name.as_str(), i))
            .collect(),
        quantities,
        memo: RefCell::new(HashMap::new()),
        busy: RefCell::new(Vec::new()),
        error: RefCell::new(None),
        report: RefCell::new(DimsReport::default()),
    };
    // Parameters and blocks, each once, in order (errors at their own place).
    for (i, p) in spec.params.iter().enumerate() {
        if !c.memo.borrow().contains_key(&p.name) {
            c.lazy(&p.name, |c| c.param_dim(i));
        }
        c.take_error()?;
    }
    for (i, b) in spec.blocks.iter().enumerate() {
        if !c.memo.borrow().contains_key(&b.name) {
            c.lazy(&b.name, |c| c.block_dim(i));
        }
        c.take_error()?;
    }
    // Element laws and values.
    for (it, el) in spec.elements.iter().zip(&c.model.elements) {
        let d = port_dims(el.domains.first().copied().flatten());
        let g = |k: usize| d.map(|x| x[k]);
        let ratio = |a: Option<Dim>, b: Option<Dim>| match (a, b) {
            (Some(a), Some(b)) => Some(a.div(b)),
            _ => None,
        };
        let dd = d.unwrap_or(free4);
        // a storage field: H is an energy of the ports' stored quantities q1.. (p1..)
        let (qk, qi) = if kind(&it.type_name) == "CF" {
            ("q", Q)
        } else {
            ("p", P)
        };
        let port_q: Vec<Dim> = el
            .domains
            .iter()
            .map(|x| port_dims(*x).unwrap_or(free4)[qi])
            .collect();
        let field_locals: Vec<String> =
            (1..=el.domains.len()).map(|k| format!("{qk}{k}")).collect();
        let fields: Vec<FieldRule> = match kind(&it.type_name) {
            "CF" | "IF" => {
                if let Some(Value::List(items)) = it
                    .field(if qk == "q" { "q0" } else { "p0" })
                    .map(|f| &f.value.value)
                {
                    for (k, v) in items.iter().enumerate() {
                        c.value(
                            v,
                            &[],
                            port_q.get(k).copied(),
                            &format!("element '{}', initial value of port {}", it.name, k + 1),
                        )?;
                    }
                }
                let locals = field_locals
                    .iter()
                    .map(String::as_str)
                    .zip(port_q.iter().copied());
                vec![("H", Some(Dimension::ENERGY.into()), locals.collect())]
            }
            "Se" => vec![("effort", g(E), vec![])],
            "Sf" => vec![("flow", g(F), vec![])],
            "C" => vec![
                ("C", ratio(g(Q), g(E)), vec![]),
                (
                    "effort",
                    g(E),
                    vec![("q", dd[Q]), ("e", dd[E]), ("f", dd[F])],
                ),
                (
                    "capacitance",
                    ratio(g(Q), g(E)),
                    vec![("e", dd[E]), ("f", dd[F])],
                ),
                ("q0", g(Q), vec![]),
                ("e0", g(E), vec![]),
            ],
            "I" => vec![
                ("I", ratio(g(P), g(F)), vec![]),
                ("flow", g(F), vec![("p", dd[P]), ("e", dd[E]), ("f", dd[F])]),
                (
                    "inertance",
                    ratio(g(P), g(F)),
                    vec![("e", dd[E]), ("f", dd[F])],
                ),
                ("p0", g(P), vec![]),
                ("f0", g(F), vec![]),
            ],
            "R" => vec![
                ("R", ratio(g(E), g(F)), vec![]),
                ("effort", g(E), vec![("e", dd[E]), ("f", dd[F])]),
                ("flow", g(F), vec![("e", dd[E]), ("f", dd[F])]),
            ],
            "TF" | "GY" => {
                let d2 = port_dims(el.domains.get(1).copied().flatten());
                let r = match (d, d2) {
                    (Some(a), Some(b)) if it.type_name.ends_with("TF") => Some(a[E].div(b[E])),
                    (Some(a), Some(b)) => Some(a[E].div(b[F])),
                    _ => None,
                };
                vec![("ratio", r, vec![])]
            }
            _ => vec![],
        };
        for (key, exp, locals) in fields {
            if let Some(f) = it.field(key) {
                c.value(
                    &f.value,
                    &locals,
                    exp,
                    &format!("element '{}', field '{key}'", it.name),
                )?;
                if text(&f.value).is_some_and(|s| !is_plain_number(s)) {
                    c.report.borrow_mut().laws += 1;
                }
            }
        }
    }
    for o in &spec.outputs {
        c.value(&o.value, &[], None, &format!("output '{}'", o.name))?;
    }
    for m in &spec.monitors {
        let sp = |s: &str| Spanned {
            value: Value::Text(s.to_string()),
            loc: m.loc.clone(),
        };
        let what = format!("monitor '{}'", m.name);
        let q = c.value(&sp(&m.quantity), &[], None, &what)?;
        let exp = if q == Dim::Free { None } else { Some(q) };
        c.value(&sp(&m.limit), &[], exp, &format!("{what}, limit"))?;
    }
    let r = *c.report.borrow();
    Ok(r)
}
