//! Submodels: a model file used as a component type by another file.
//!
//! A file with `[ports]` (names bound to inner junctions), `[parameters]` (with unit,
//! default and range) and signal `[inputs]`/`[outputs]` can be instantiated from another
//! file's `[components]` table, by path (`type = "lib/prop_valve.toml"`, relative to the
//! using file) or by name (`type = "prop_valve"`, found as `prop_valve.toml` in the
//! folders of `[model] uses`, then in those of the `POWERBOND_PATH` variable). Reading
//! inlines every instance: its names are qualified by the instance name (`axis.valve.Q_N`),
//! its ports become the inner ends they stand for, its inputs become expression signals
//! (`axis.u`) given by the instance, its outputs expression signals (`axis.x_v`).
//!
//! Errors found inside a submodel name the chain of instances, outermost first:
//! `top.toml:12:3: in instance 'axis' (lib/axis.toml:8:5): in instance 'valve'
//! (lib/prop_valve.toml:20:1): ...`.

use crate::graph::Loc;
use crate::spec::{
    BondSpec, ErrorKind, Field, InstanceSpec, ItemSpec, ModelError, ModelSpec, ParamBound, Spanned,
    Value,
};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

/// Deepest nesting of submodel instances accepted (a file that uses a file that uses ...).
pub const MAX_SUBMODEL_DEPTH: usize = 32;

/// The environment variable holding the library folders searched for submodel types by
/// name, separated by `:` (`;` on Windows), after a file's own `[model] uses` folders.
pub const PATH_VAR: &str = "POWERBOND_PATH";

/// The folders of [`PATH_VAR`], in order.
pub fn search_path() -> Vec<PathBuf> {
    std::env::var_os(PATH_VAR)
        .map(|v| {
            std::env::split_paths(&v)
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        })
        .unwrap_or_default()
}

/// The folder of a model file named `file` (the current folder for a bare name).
pub fn folder_of(file: &str) -> PathBuf {
    Path::new(file)
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// The folders searched for submodel types by name from the file `file` declaring
/// `uses`: those folders (relative to the file), then [`search_path`].
pub fn library_folders(file: &str, uses: &[String]) -> Vec<PathBuf> {
    let dir = folder_of(file);
    uses.iter()
        .map(|u| {
            // `uses = ["."]`: the file's own folder, written without `./`
            Path::new(u)
                .components()
                .filter(|c| !matches!(c, std::path::Component::CurDir))
                .fold(dir.clone(), |p, c| p.join(c))
        })
        .chain(search_path())
        .collect()
}

/// The submodel file a component type names, seen from the file `file`: `Ok(None)` for a
/// built-in component type (and for a name found nowhere: the component expansion then
/// reports it as unknown), an error for a path that names no file.
pub fn resolve_type(
    type_name: &str,
    file: &str,
    uses: &[String],
) -> Result<Option<PathBuf>, String> {
    if type_name.ends_with(".toml") || type_name.contains('/') {
        let p = folder_of(file).join(type_name);
        return if p.is_file() {
            Ok(Some(p))
        } else {
            Err(format!("submodel file '{}' not found", p.display()))
        };
    }
    if crate::components::find(type_name).is_some() {
        return Ok(None);
    }
    let name = format!("{type_name}.toml");
    Ok(library_folders(file, uses)
        .into_iter()
        .map(|d| d.join(&name))
        .find(|p| p.is_file()))
}

/// Inline the submodel instances of a model read from a file (and make its own signal
/// inputs, for a file run on its own, the signals of their defaults).
pub(crate) fn inline_top(spec: &mut ModelSpec) -> Result<(), ModelError> {
    let mut stack = vec![(canonical(Path::new(&spec.file)), spec.file.clone())];
    inline(spec, &mut stack)?;
    for i in spec.interface.inputs.clone() {
        let Some(d) = i.default.clone() else {
            return Err(ModelError::new(
                ErrorKind::Missing,
                i.loc.clone(),
                format!(
                    "input '{}' has no default: a model run on its own needs one (`default = ...`); an instance of it gives the value",
                    i.name
                ),
            ));
        };
        let value = expr_value(d);
        spec.blocks.push(ItemSpec {
            name: i.name.clone(),
            type_name: "expression".into(),
            type_loc: i.loc.clone(),
            fields: vec![Field {
                key: "expr".into(),
                key_loc: i.loc.clone(),
                value,
            }],
            loc: i.loc.clone(),
            component: None,
        });
    }
    Ok(())
}

fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

fn place(l: &Loc, file: &str) -> Loc {
    let mut l = l.clone();
    if l.file.is_empty() {
        l.file = file.to_string();
    }
    l
}

/// An error inside instance `name` (declared at `at`), named with the chain.
pub(crate) fn in_instance(name: &str, at: &Loc, e: ModelError) -> ModelError {
    ModelError::new(
        e.kind,
        at.clone(),
        format!("in instance '{name}' ({}): {}", e.loc, e.message),
    )
}

/// A number or text value as an expression text value.
fn expr_value(v: Spanned) -> Spanned {
    match v.value {
        Value::Number(x) => Spanned {
            value: Value::Text(format!("{x:e}")),
            loc: v.loc,
        },
        _ => v,
    }
}

/// Inline every submodel instance of `spec` (recursively).
fn inline(spec: &mut ModelSpec, stack: &mut Vec<(PathBuf, String)>) -> Result<(), ModelError> {
    let comps = std::mem::take(&mut spec.components);
    // the file's own bonds (those of the instances are added after them)
    let own = spec.bonds.len();
    // "inst.PORT" -> (inner end, uses)
    let mut ports: HashMap<String, (String, usize)> = HashMap::new();
    let mut subs: Vec<(String, Vec<String>, Loc, String)> = Vec::new();
    for inst in comps {
        let tloc = place(&inst.type_loc, &spec.file);
        let iloc = place(&inst.loc, &spec.file);
        let path = match resolve_type(&inst.type_name, &spec.file, &spec.interface.uses) {
            Ok(Some(p)) => p,
            Ok(None) => {
                spec.components.push(inst);
                continue;
            }
            Err(m) => {
                return Err(ModelError::new(
                    ErrorKind::Missing,
                    tloc,
                    format!("{m} (the type of instance '{}')", inst.name),
                ))
            }
        };
        let shown = path.display().to_string();
        let canon = canonical(&path);
        if let Some(k) = stack.iter().position(|(c, _)| *c == canon) {
            let chain: Vec<&str> = stack[k..]
                .iter()
                .map(|(_, s)| s.as_str())
                .chain([shown.as_str()])
                .collect();
            return Err(ModelError::new(
                ErrorKind::Cycle,
                tloc,
                format!(
                    "submodels use each other in a cycle: {}",
                    chain.join(" -> ")
                ),
            ));
        }
        if stack.len() > MAX_SUBMODEL_DEPTH {
            return Err(ModelError::new(
                ErrorKind::Cycle,
                tloc,
                format!("submodels nested deeper than {MAX_SUBMODEL_DEPTH} levels"),
            ));
        }
        let sub = (|| {
            let bytes = super::read_input_file(&path, "cannot read the submodel file")?;
            let text = super::text_of(&shown, &bytes)?;
            let mut sub = super::toml::parse_model_str(&shown, text)?;
            stack.push((canon.clone(), shown.clone()));
            let r = inline(&mut sub, stack);
            stack.pop();
            r.map(|_| sub)
        })()
        .map_err(|e| in_instance(&inst.name, &iloc, e))?;
        let names: Vec<String> = sub.interface.ports.iter().map(|p| p.name.clone()).collect();
        for (port, inner) in add_instance(spec, &inst, sub, &iloc)? {
            ports.insert(format!("{}.{port}", inst.name), (inner, 0));
        }
        subs.push((inst.name.clone(), names, iloc, shown));
    }
    if subs.is_empty() {
        return Ok(());
    }
    // Bonds and own ports that name a port of an instance go to the inner end.
    let file = spec.file.clone();
    let mut fix = |end: &mut String, loc: &Loc| -> Result<(), ModelError> {
        let e = end.trim().to_string();
        if let Some((inner, uses)) = ports.get_mut(&e) {
            *uses += 1;
            if *uses > 1 {
                return Err(ModelError::new(
                    ErrorKind::Port,
                    place(loc, &file),
                    format!("port '{e}' is bonded twice: a submodel port takes one bond (bond a junction to it to branch)"),
                ));
            }
            *end = inner.clone();
            return Ok(());
        }
        let head = e.split('.').next().unwrap_or("");
        if let Some((name, list, _, _)) = subs.iter().find(|s| s.0 == head) {
            let msg = if e == *name {
                format!("bond to submodel instance '{name}' must name one of its ports ('{name}.PORT': {})", list.join(", "))
            } else {
                format!(
                    "submodel instance '{name}' has no port '{}' (its ports: {})",
                    &e[name.len() + 1..],
                    list.join(", ")
                )
            };
            return Err(ModelError::new(ErrorKind::Port, place(loc, &file), msg));
        }
        Ok(())
    };
    for b in spec.bonds.iter_mut().take(own) {
        let (fl, tl) = (b.from_loc.clone(), b.to_loc.clone());
        fix(&mut b.from, &fl)?;
        fix(&mut b.to, &tl)?;
    }
    for p in spec.interface.ports.iter_mut() {
        let l = p.loc.clone();
        fix(&mut p.at, &l)?;
    }
    for (name, list, iloc, shown) in &subs {
        for port in list {
            if ports
                .get(&format!("{name}.{port}"))
                .is_some_and(|p| p.1 == 0)
            {
                return Err(ModelError::new(
                    ErrorKind::Connection,
                    iloc.clone(),
                    format!("port '{port}' of submodel instance '{name}' ({shown}) is left open: bond it ('{name}.{port} -> ...')"),
                ));
            }
        }
    }
    Ok(())
}

/// Rename the names of a text (expression or bond end) for which `f` gives a new name.
fn rename_words(text: &str, f: &dyn Fn(&str) -> Option<String>) -> String {
    let mut out = String::with_capacity(text.len() + 16);
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'.') {
                i += 1;
            }
            let word = &text[start..i];
            match f(word) {
                Some(w) => out.push_str(&w),
                None => out.push_str(word),
            }
        } else if c.is_ascii_digit() || (c == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            // a number, with its exponent (`1e-3`): no name inside
            let start = i;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || b[i] == b'.'
                    || ((b[i] == b'e' || b[i] == b'E')
                        && b.get(i + 1)
                            .is_some_and(|n| n.is_ascii_digit() || *n == b'-' || *n == b'+'))
                    || ((b[i] == b'-' || b[i] == b'+')
                        && i > start
                        && matches!(b[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            out.push_str(&text[start..i]);
        } else {
            let ch = text[i..].chars().next().unwrap_or(' ');
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

/// Add one instance of the (already inlined) submodel `sub` to `spec`; its ports and
/// the inner ends they stand for.
fn add_instance(
    spec: &mut ModelSpec,
    inst: &ItemSpec,
    sub: ModelSpec,
    iloc: &Loc,
) -> Result<Vec<(String, String)>, ModelError> {
    let prefix = inst.name.as_str();
    let fail = |kind: ErrorKind, loc: Loc, msg: String| Err(ModelError::new(kind, loc, msg));
    if prefix.contains('.')
        || spec
            .elements
            .iter()
            .chain(&spec.blocks)
            .chain(&spec.components)
            .any(|e| e.name == prefix)
        || spec.params.iter().any(|p| p.name == prefix)
    {
        return fail(
            ErrorKind::Duplicate,
            iloc.clone(),
            format!("the component name '{prefix}' is taken or not valid"),
        );
    }
    let first = |n: &str| n.split('.').next().unwrap_or("").to_string();
    let mut locals: HashSet<String> = HashSet::new();
    for n in sub
        .params
        .iter()
        .map(|p| &p.name)
        .chain(sub.elements.iter().map(|e| &e.name))
        .chain(sub.blocks.iter().map(|e| &e.name))
        .chain(sub.components.iter().map(|e| &e.name))
        .chain(sub.outputs.iter().map(|e| &e.name))
        .chain(sub.interface.inputs.iter().map(|e| &e.name))
    {
        locals.insert(first(n));
    }
    let rename =
        |w: &str| -> Option<String> { locals.contains(&first(w)).then(|| format!("{prefix}.{w}")) };
    let q = |w: &str| rename(w).unwrap_or_else(|| w.to_string());
    let qt = |s: &str| -> String {
        if crate::units::parse_quantity(s.trim()).is_ok() {
            s.to_string()
        } else {
            rename_words(s, &rename)
        }
    };
    fn qv(v: &Spanned, qt: &dyn Fn(&str) -> String) -> Spanned {
        let value = match &v.value {
            Value::Text(s) => Value::Text(qt(s)),
            Value::List(l) => Value::List(l.iter().map(|x| qv(x, qt)).collect()),
            other => other.clone(),
        };
        Spanned {
            value,
            loc: v.loc.clone(),
        }
    }
    let chain = |c: &Option<String>| {
        Some(match c {
            Some(c) => format!("{prefix}.{c}"),
            None => prefix.to_string(),
        })
    };
    let shown = sub.file.clone();
    // The instance's fields: parameters and inputs of the submodel.
    let mut given: HashMap<&str, &Field> = HashMap::new();
    let mut inputs: HashMap<&str, &Field> = HashMap::new();
    for f in &inst.fields {
        if f.key == "description" {
            continue;
        }
        if sub
            .params
            .iter()
            .any(|p| p.component.is_none() && p.name == f.key)
        {
            given.insert(&f.key, f);
        } else if sub.interface.inputs.iter().any(|i| i.name == f.key) {
            inputs.insert(&f.key, f);
        } else {
            let mut expected: Vec<&str> = sub
                .params
                .iter()
                .filter(|p| p.component.is_none())
                .map(|p| p.name.as_str())
                .collect();
            expected.extend(sub.interface.inputs.iter().map(|i| i.name.as_str()));
            return fail(
                ErrorKind::UnknownKey,
                place(&f.key_loc, &spec.file),
                format!(
                    "submodel instance '{prefix}' ({shown}) has no parameter or input '{}' (expected one of: {})",
                    f.key,
                    expected.join(", ")
                ),
            );
        }
    }
    // Parameters: the instance's value (an expression of the using file) or the default.
    for p in &sub.params {
        let decl = sub.interface.params.iter().find(|d| d.name == p.name);
        let value = match given.get(p.name.as_str()) {
            Some(f) => {
                let v = Spanned {
                    value: f.value.value.clone(),
                    loc: place(&f.value.loc, &spec.file),
                };
                if let Some(d) = decl {
                    check_given(prefix, &p.name, &v, d)?;
                }
                v
            }
            None => qv(&p.value, &qt),
        };
        spec.params.push(crate::spec::ParamSpec {
            name: q(&p.name),
            value,
            description: p.description.clone(),
            loc: p.loc.clone(),
            component: chain(&p.component),
        });
    }
    for d in &sub.interface.params {
        if d.min.is_some() || d.max.is_some() {
            spec.bounds.push(ParamBound {
                name: q(&d.name),
                min: d.min,
                max: d.max,
                unit: d.unit.clone().unwrap_or_default(),
                loc: d.loc.clone(),
            });
        }
    }
    for b in &sub.bounds {
        spec.bounds.push(ParamBound {
            name: q(&b.name),
            ..b.clone()
        });
    }
    // Inputs: expression signals `instance.u`.
    for i in &sub.interface.inputs {
        let value = match inputs.get(i.name.as_str()) {
            Some(f) => Spanned {
                value: f.value.value.clone(),
                loc: place(&f.value.loc, &spec.file),
            },
            None => match &i.default {
                Some(d) => qv(d, &qt),
                None => {
                    return fail(
                        ErrorKind::Missing,
                        iloc.clone(),
                        format!(
                            "submodel instance '{prefix}' ({shown}) needs its input '{}'{}",
                            i.name,
                            if i.description.is_empty() {
                                String::new()
                            } else {
                                format!(" ({})", i.description)
                            }
                        ),
                    )
                }
            },
        };
        spec.blocks.push(ItemSpec {
            name: q(&i.name),
            type_name: "expression".into(),
            type_loc: i.loc.clone(),
            fields: vec![Field {
                key: "expr".into(),
                key_loc: i.loc.clone(),
                value: expr_value(value),
            }],
            loc: i.loc.clone(),
            component: Some(prefix.to_string()),
        });
    }
    let item = |it: &ItemSpec| ItemSpec {
        name: q(&it.name),
        type_name: it.type_name.clone(),
        type_loc: it.type_loc.clone(),
        fields: it
            .fields
            .iter()
            .map(|f| Field {
                key: f.key.clone(),
                key_loc: f.key_loc.clone(),
                value: qv(&f.value, &qt),
            })
            .collect(),
        loc: it.loc.clone(),
        component: chain(&it.component),
    };
    spec.elements.extend(sub.elements.iter().map(item));
    spec.blocks.extend(sub.blocks.iter().map(item));
    for c in &sub.components {
        let mut it = item(c);
        // a built-in component without `fluid` uses the submodel's own fluid when it has one
        let uses_fluid = crate::components::find(&c.type_name).is_some_and(|d| d.uses_fluid);
        if uses_fluid && c.field("fluid").is_none() && locals.contains("fluid") {
            it.fields.push(Field {
                key: "fluid".into(),
                key_loc: c.loc.clone(),
                value: Spanned {
                    value: Value::Text(format!("{prefix}.fluid")),
                    loc: c.loc.clone(),
                },
            });
        }
        spec.components.push(it);
    }
    for o in &sub.outputs {
        spec.blocks.push(ItemSpec {
            name: q(&o.name),
            type_name: "expression".into(),
            type_loc: o.loc.clone(),
            fields: vec![Field {
                key: "expr".into(),
                key_loc: o.loc.clone(),
                value: expr_value(qv(&o.value, &qt)),
            }],
            loc: o.loc.clone(),
            component: Some(prefix.to_string()),
        });
    }
    for (k, b) in sub.bonds.iter().enumerate() {
        spec.bonds.push(BondSpec {
            name: Some(match &b.name {
                Some(n) => format!("{prefix}.{n}"),
                None => format!("{prefix}.b{}", k + 1),
            }),
            from: q(b.from.trim()),
            from_loc: b.from_loc.clone(),
            to: q(b.to.trim()),
            to_loc: b.to_loc.clone(),
        });
    }
    for m in &sub.monitors {
        let mut m = m.clone();
        m.name = format!("{prefix}.{}", m.name);
        m.quantity = qt(&m.quantity);
        m.limit = qt(&m.limit);
        spec.monitors.push(m);
    }
    spec.instances.push(InstanceSpec {
        name: prefix.to_string(),
        type_name: inst.type_name.clone(),
        file: shown.clone(),
        loc: iloc.clone(),
    });
    for i in &sub.instances {
        spec.instances.push(InstanceSpec {
            name: format!("{prefix}.{}", i.name),
            ..i.clone()
        });
    }
    // Ports: the inner end each stands for, which must be an inner element or component.
    let inner: HashSet<String> = sub
        .elements
        .iter()
        .chain(&sub.components)
        .map(|e| first(&e.name))
        .collect();
    let mut out = Vec::new();
    for p in &sub.interface.ports {
        if !inner.contains(&first(&p.at)) {
            return Err(in_instance(
                prefix,
                iloc,
                ModelError::new(
                    ErrorKind::UnknownName,
                    p.loc.clone(),
                    format!(
                        "port '{}' stands for '{}', which is not an element or component of the submodel",
                        p.name, p.at
                    ),
                ),
            ));
        }
        out.push((p.name.clone(), q(&p.at)));
    }
    Ok(out)
}

/// Check an instance's value for a declared parameter: its unit's dimension, and its range
/// when it is a number or a quantity.
fn check_given(
    inst: &str,
    name: &str,
    v: &Spanned,
    d: &crate::spec::ParamDecl,
) -> Result<(), ModelError> {
    let x = match &v.value {
        Value::Number(x) => Some(*x),
        Value::Text(s) => match crate::units::parse_quantity(s.trim()) {
            Ok(q) => {
                let bare = q.dim == crate::units::Dimension::NONE
                    && !s.trim().contains(char::is_whitespace);
                if let Some(dim) = d.dim {
                    if q.dim != dim && !bare {
                        return Err(ModelError::new(
                            ErrorKind::Unit,
                            v.loc.clone(),
                            format!(
                                "instance '{inst}', parameter '{name}': '{s}' is {}, expected {}",
                                q.dim.describe(),
                                dim.describe(),
                            ),
                        ));
                    }
                }
                Some(q.value)
            }
            Err(_) => None,
        },
        _ => None,
    };
    if let Some(x) = x {
        range(
            inst,
            name,
            x,
            d.min,
            d.max,
            d.unit.as_deref().unwrap_or(""),
            &v.loc,
        )?;
    }
    Ok(())
}

/// The range check of a parameter value `x` (SI).
pub(crate) fn range(
    inst: &str,
    name: &str,
    x: f64,
    min: Option<f64>,
    max: Option<f64>,
    unit: &str,
    loc: &Loc,
) -> Result<(), ModelError> {
    let what = if inst.is_empty() {
        format!("parameter '{name}'")
    } else {
        format!("instance '{inst}', parameter '{name}'")
    };
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" (declared in {unit}; the values here are SI)")
    };
    if let Some(m) = min {
        if x < m || x.is_nan() {
            return Err(ModelError::new(
                ErrorKind::NonPhysical,
                loc.clone(),
                format!("{what} is {x}, below its min {m}{unit}"),
            ));
        }
    }
    if let Some(m) = max {
        if x > m || x.is_nan() {
            return Err(ModelError::new(
                ErrorKind::NonPhysical,
                loc.clone(),
                format!("{what} is {x}, above its max {m}{unit}"),
            ));
        }
    }
    Ok(())
}

/// Name the chain of instances for an error found after inlining whose place is inside
/// a submodel file: the instance is the deepest one whose qualified name the message
/// names (`'axis.valve.R'`), else the first instance of that file.
pub(crate) fn with_chain(spec: &ModelSpec, e: ModelError) -> ModelError {
    if e.loc.file.is_empty() || e.loc.file == spec.file || spec.instances.is_empty() {
        return e;
    }
    let of_file: Vec<&InstanceSpec> = spec
        .instances
        .iter()
        .filter(|i| i.file == e.loc.file)
        .collect();
    let Some(inst) = of_file
        .iter()
        .filter(|i| {
            e.message.contains(&format!("'{}.", i.name))
                || e.message.contains(&format!("'{}'", i.name))
        })
        .max_by_key(|i| i.name.len())
        .or(of_file.first())
    else {
        return e;
    };
    // From the innermost instance outwards.
    let mut err = e;
    let parts: Vec<&str> = inst.name.split('.').collect();
    for k in (1..=parts.len()).rev() {
        let q = parts[..k].join(".");
        let Some(i) = spec.instances.iter().find(|i| i.name == q) else {
            break;
        };
        err = in_instance(parts[k - 1], &i.loc, err);
    }
    err
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renaming_leaves_numbers_functions_and_free_names() {
        let f = |w: &str| matches!(w.split('.').next(), Some("K" | "C1")).then(|| format!("a.{w}"));
        assert_eq!(
            rename_words("K*1e-3 + sqrt(C1.e) - fluid.beta + 2.5E+2*t", &f),
            "a.K*1e-3 + sqrt(a.C1.e) - fluid.beta + 2.5E+2*t"
        );
    }
}
