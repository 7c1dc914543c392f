//! Reading the sections that make a model file usable as a submodel: `[parameters]`
//! entries with `unit`, `min` and `max`, `[ports]`, `[inputs]` and `[model] uses`.

use super::{Reader, SV};
use crate::spec::{ErrorKind, ModelError, ModelSpec, ParamDecl, ParamSpec, PortSpec, SignalSpec};
use toml::de::DeValue;

impl Reader<'_> {
    /// `[parameters]`: `name = value` or `name = { value, description, unit, min, max }`
    /// (`default` is another spelling of `value`).
    pub(super) fn parameters(&self, v: &SV<'_>, spec: &mut ModelSpec) -> Result<(), ModelError> {
        for (pk, pv) in self.table(v, "[parameters]")?.iter() {
            let name = pk.get_ref().to_string();
            let at = pk.span().start;
            let (value, description) = match pv.get_ref() {
                DeValue::Table(t) => {
                    let mut value = None;
                    let mut desc = String::new();
                    let mut decl = ParamDecl {
                        name: name.clone(),
                        unit: None,
                        dim: None,
                        min: None,
                        max: None,
                        loc: self.loc(at),
                    };
                    let mut limits = Vec::new();
                    for (fk, fv) in t.iter() {
                        match fk.get_ref().as_ref() {
                            "value" | "default" => {
                                if value.is_some() {
                                    return Err(self.err(
                                        ErrorKind::Duplicate,
                                        fk.span().start,
                                        format!("parameter '{name}' has both 'value' and 'default' (they mean the same)"),
                                    ));
                                }
                                value = Some(self.value(fv, &format!("parameter '{name}'"))?)
                            }
                            "description" => desc = self.string(fv, "description")?,
                            "unit" => {
                                let u = self.string(fv, &format!("unit of parameter '{name}'"))?;
                                let q = crate::units::parse_quantity(&format!("1 {u}"))
                                    .or_else(|_| crate::units::parse_quantity(&u))
                                    .map_err(|e| {
                                        self.err(
                                            ErrorKind::Unit,
                                            fv.span().start + 1,
                                            format!("unit of parameter '{name}': {e}"),
                                        )
                                    })?;
                                decl.dim = Some(q.dim);
                                decl.unit = Some(u);
                            }
                            key @ ("min" | "max") => limits.push((key == "min", fv)),
                            other => {
                                return Err(self.err(
                                    ErrorKind::UnknownKey,
                                    fk.span().start,
                                    format!(
                                        "unknown key '{other}' in parameter '{name}' (expected value, default, description, unit, min, max)"
                                    ),
                                ))
                            }
                        }
                    }
                    for (is_min, fv) in limits {
                        let what =
                            format!("parameter '{name}', {}", if is_min { "min" } else { "max" });
                        let x = self.limit(fv, &what, decl.dim)?;
                        if is_min {
                            decl.min = Some(x);
                        } else {
                            decl.max = Some(x);
                        }
                    }
                    if let (Some(a), Some(b)) = (decl.min, decl.max) {
                        if a > b {
                            return Err(self.err(
                                ErrorKind::NonPhysical,
                                at,
                                format!("parameter '{name}': min {a} is above max {b}"),
                            ));
                        }
                    }
                    let value = value.ok_or_else(|| {
                        self.err(
                            ErrorKind::Missing,
                            at,
                            format!("parameter '{name}' has no 'value'"),
                        )
                    })?;
                    if decl.unit.is_some() || decl.min.is_some() || decl.max.is_some() {
                        spec.interface.params.push(decl);
                    }
                    (value, desc)
                }
                _ => (
                    self.value(pv, &format!("parameter '{name}'"))?,
                    String::new(),
                ),
            };
            spec.params.push(ParamSpec {
                name,
                value,
                description,
                loc: self.loc(at),
                component: None,
            });
        }
        Ok(())
    }

    /// A `min` or `max`: a number (SI) or a quantity of the declared unit's dimension.
    fn limit(
        &self,
        v: &SV<'_>,
        what: &str,
        dim: Option<crate::units::Dimension>,
    ) -> Result<f64, ModelError> {
        let at = v.span().start;
        match v.get_ref() {
            DeValue::String(s) => {
                let q = crate::units::parse_quantity(s)
                    .map_err(|e| self.err(ErrorKind::Unit, at + 1, format!("{what}: {e}")))?;
                if let Some(d) = dim {
                    let bare = q.dim == crate::units::Dimension::NONE
                        && !s.trim().contains(char::is_whitespace);
                    if q.dim != d && !bare {
                        return Err(self.err(
                            ErrorKind::Unit,
                            at + 1,
                            format!(
                                "{what}: '{s}' is {}, expected {}",
                                q.dim.describe(),
                                d.describe()
                            ),
                        ));
                    }
                }
                Ok(q.value)
            }
            _ => self.number(v, what),
        }
    }

    /// `[ports]`: `A = { at = "J_A", domain = "hydraulic", description = "..." }`.
    pub(super) fn ports(&self, v: &SV<'_>, out: &mut Vec<PortSpec>) -> Result<(), ModelError> {
        for (k, pv) in self.table(v, "[ports]")?.iter() {
            let name = k.get_ref().to_string();
            let off = k.span().start;
            self.local_name(&name, off, "port")?;
            let mut at = None;
            let mut domain = None;
            let mut description = String::new();
            for (fk, fv) in self.table(pv, &format!("port '{name}'"))?.iter() {
                match fk.get_ref().as_ref() {
                    "at" => at = Some(self.string(fv, &format!("port '{name}', at"))?),
                    "domain" => {
                        let d = self.string(fv, &format!("port '{name}', domain"))?;
                        domain = Some(crate::graph::Domain::parse(&d).ok_or_else(|| {
                            self.err(
                                ErrorKind::Domain,
                                fv.span().start + 1,
                                format!("port '{name}': unknown domain '{d}'"),
                            )
                        })?);
                    }
                    "description" => description = self.string(fv, "description")?,
                    other => {
                        return Err(self.err(
                            ErrorKind::UnknownKey,
                            fk.span().start,
                            format!("unknown key '{other}' in port '{name}' (expected at, domain, description)"),
                        ))
                    }
                }
            }
            let (Some(at), Some(domain)) = (at, domain) else {
                return Err(self.err(
                    ErrorKind::Missing,
                    off,
                    format!(
                        "port '{name}' needs 'at' (the inner junction it stands for) and 'domain'"
                    ),
                ));
            };
            out.push(PortSpec {
                name,
                at: at.trim().to_string(),
                domain,
                description,
                loc: self.loc(off),
            });
        }
        Ok(())
    }

    /// `[inputs]`: `u = { unit = "1", description = "...", default = "0" }`.
    pub(super) fn inputs(&self, v: &SV<'_>, out: &mut Vec<SignalSpec>) -> Result<(), ModelError> {
        for (k, iv) in self.table(v, "[inputs]")?.iter() {
            let name = k.get_ref().to_string();
            let off = k.span().start;
            self.local_name(&name, off, "input")?;
            let mut s = SignalSpec {
                name: name.clone(),
                unit: String::new(),
                description: String::new(),
                default: None,
                loc: self.loc(off),
            };
            for (fk, fv) in self.table(iv, &format!("input '{name}'"))?.iter() {
                match fk.get_ref().as_ref() {
                    "unit" => s.unit = self.string(fv, "unit")?,
                    "description" => s.description = self.string(fv, "description")?,
                    "default" => s.default = Some(self.value(fv, &format!("input '{name}'"))?),
                    other => {
                        return Err(self.err(
                            ErrorKind::UnknownKey,
                            fk.span().start,
                            format!("unknown key '{other}' in input '{name}' (expected unit, description, default)"),
                        ))
                    }
                }
            }
            out.push(s);
        }
        Ok(())
    }

    /// `[model] uses = ["lib", ...]`.
    pub(super) fn uses(&self, v: &SV<'_>) -> Result<Vec<String>, ModelError> {
        let at = v.span().start;
        let DeValue::Array(a) = v.get_ref() else {
            return Err(self.err(
                ErrorKind::Type,
                at,
                "[model] uses must be a list of folders (`uses = [\"lib\"]`)",
            ));
        };
        a.iter()
            .map(|x| self.string(x, "a folder of [model] uses"))
            .collect()
    }

    fn local_name(&self, name: &str, off: usize, what: &str) -> Result<(), ModelError> {
        if name.is_empty() || name.contains('.') {
            return Err(self.err(
                ErrorKind::Syntax,
                off,
                format!("{what} name '{name}' must be a plain name (no dots)"),
            ));
        }
        Ok(())
    }
}
