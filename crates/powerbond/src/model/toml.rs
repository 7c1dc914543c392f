//! Reading the TOML model format into a [`ModelSpec`] (see docs/model-format.md).

use crate::graph::Loc;
use crate::spec::{
    BondSpec, ErrorKind, Field, ItemSpec, ModelError, ModelSpec, OutputSpec, SourceMap, Spanned,
    Value,
};

mod iface;
use toml::de::{DeTable, DeValue};

/// The model format version this reader understands.
pub const FORMAT_VERSION: i64 = 1;

/// Largest model or experiment file accepted (bytes): 16 MiB, far above any real model,
/// so a wrong file (a log, a data dump) is refused at once instead of parsed.
pub const MAX_FILE_BYTES: usize = 16 << 20;

/// Deepest nesting of arrays, tables and dotted-key parts accepted before parsing (the
/// TOML parser and the reader recurse on nesting; real models need fewer than 5 levels).
pub const MAX_NESTING: usize = 64;

/// Refuse text that is too large or nested too deeply, before the TOML parser sees it.
/// The scan skips strings and comments; depth counts open `[`/`{` plus the dots of the
/// key being written (a dotted key `a.b.c` nests tables too).
pub(crate) fn guard_text(map: &SourceMap, text: &str) -> Result<(), ModelError> {
    if text.len() > MAX_FILE_BYTES {
        return Err(ModelError::new(
            ErrorKind::Syntax,
            map.loc(0),
            format!(
                "the file is {:.1} MB; model and experiment files are limited to {} MB",
                text.len() as f64 / 1e6,
                MAX_FILE_BYTES >> 20
            ),
        ));
    }
    let b = text.as_bytes();
    let mut stack: Vec<u8> = Vec::new();
    let mut key = true; // writing a key (dots nest), not a value
    let mut dots = 0usize;
    let mut i = 0;
    let deep = |off: usize| {
        ModelError::new(
            ErrorKind::Syntax,
            map.loc(off),
            format!(
                "nesting deeper than {MAX_NESTING} levels (arrays, tables or dotted keys): not a model file"
            ),
        )
    };
    while i < b.len() {
        let c = b[i];
        match c {
            b'#' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' | b'\'' => {
                let triple = b.get(i..i + 3) == Some(&[c, c, c][..]);
                i += if triple { 3 } else { 1 };
                while i < b.len() {
                    if c == b'"' && b[i] == b'\\' {
                        i += 2;
                        continue;
                    }
                    if triple {
                        if b.get(i..i + 3) == Some(&[c, c, c][..]) {
                            i += 3;
                            break;
                        }
                    } else if b[i] == c || b[i] == b'\n' {
                        i += 1;
                        break;
                    }
                    i += 1;
                }
                continue;
            }
            b'[' | b'{' => {
                stack.push(c);
                if c == b'{' {
                    key = true;
                    dots = 0;
                }
                if stack.len() + dots > MAX_NESTING {
                    return Err(deep(i));
                }
            }
            b']' | b'}' => {
                stack.pop();
            }
            b'=' => {
                key = false;
                dots = 0;
            }
            b',' if stack.last() == Some(&b'{') => {
                key = true;
                dots = 0;
            }
            b'\n' if stack.is_empty() => {
                key = true;
                dots = 0;
            }
            b'.' if key => {
                dots += 1;
                if stack.len() + dots > MAX_NESTING {
                    return Err(deep(i));
                }
            }
            _ => {}
        }
        i += 1;
    }
    Ok(())
}

type SV<'a> = toml::Spanned<DeValue<'a>>;

struct Reader<'s> {
    map: &'s SourceMap,
}

impl<'s> Reader<'s> {
    fn loc(&self, off: usize) -> Loc {
        self.map.loc(off)
    }

    fn err(&self, kind: ErrorKind, off: usize, msg: impl Into<String>) -> ModelError {
        ModelError::new(kind, self.loc(off), msg)
    }

    /// Convert a TOML value to a spec value.
    fn value(&self, v: &SV<'_>, what: &str) -> Result<Spanned, ModelError> {
        let span = v.span();
        let value = match v.get_ref() {
            DeValue::String(s) => {
                // Point inside the quotes.
                let text = self.map_text(span.start, span.end);
                let skip = if text.starts_with("\"\"\"") || text.starts_with("'''") {
                    3
                } else {
                    1
                };
                return Ok(Spanned {
                    value: Value::Text(s.to_string()),
                    loc: self.loc(span.start + skip),
                });
            }
            DeValue::Integer(i) => {
                let s = i.as_str().replace('_', "");
                let n = i64::from_str_radix(&s, i.radix()).map_err(|_| {
                    self.err(
                        ErrorKind::Type,
                        span.start,
                        format!("{what}: integer out of range"),
                    )
                })?;
                Value::Number(n as f64)
            }
            DeValue::Float(f) => {
                let s = f.as_str().replace('_', "");
                let x: f64 = s.parse().map_err(|_| {
                    self.err(
                        ErrorKind::Type,
                        span.start,
                        format!("{what}: bad number '{s}'"),
                    )
                })?;
                if !x.is_finite() {
                    return Err(self.err(
                        ErrorKind::NonPhysical,
                        span.start,
                        format!("{what}: value {s} is not finite"),
                    ));
                }
                Value::Number(x)
            }
            DeValue::Boolean(b) => Value::Bool(*b),
            DeValue::Array(a) => {
                let mut items = Vec::new();
                for x in a.iter() {
                    items.push(self.value(x, what)?);
                }
                Value::List(items)
            }
            DeValue::Datetime(_) => {
                return Err(self.err(
                    ErrorKind::Type,
                    span.start,
                    format!("{what}: a date is not a valid value"),
                ))
            }
            DeValue::Table(_) => {
                return Err(self.err(
                    ErrorKind::Type,
                    span.start,
                    format!("{what}: expected a number or a string, found a table"),
                ))
            }
        };
        Ok(Spanned {
            value,
            loc: self.loc(span.start),
        })
    }

    fn map_text(&self, a: usize, b: usize) -> &str {
        self.map_source().get(a..b).unwrap_or("")
    }

    fn map_source(&self) -> &str {
        self.map.text()
    }

    fn table<'a, 'b>(&self, v: &'b SV<'a>, what: &str) -> Result<&'b DeTable<'a>, ModelError> {
        v.get_ref().as_table().ok_or_else(|| {
            self.err(
                ErrorKind::Type,
                v.span().start,
                format!("{what} must be a table, found {}", v.get_ref().type_str()),
            )
        })
    }

    fn string(&self, v: &SV<'_>, what: &str) -> Result<String, ModelError> {
        v.get_ref().as_str().map(str::to_string).ok_or_else(|| {
            self.err(
                ErrorKind::Type,
                v.span().start,
                format!("{what} must be a string, found {}", v.get_ref().type_str()),
            )
        })
    }

    /// `atol`: a positive number (or quantity text) or `"nominal"`.
    fn atol(&self, v: &SV<'_>, what: &str) -> Result<crate::graph::Atol, ModelError> {
        use crate::graph::Atol;
        let at = v.span().start;
        let a = match v.get_ref() {
            DeValue::String(s) if Atol::is_nominal(s) => Atol::Nominal,
            _ => {
                let x = self.number(v, what)?;
                Atol::value(x).map_err(|e| {
                    self.err(
                        ErrorKind::NonPhysical,
                        at,
                        format!("{what}: {e} (or \"nominal\": rtol times the nominal magnitude of each state)"),
                    )
                })?
            }
        };
        Ok(a)
    }

    /// `[simulation.nominal]`: `domain = { effort = .., flow = .. }` (units of the
    /// domain's effort and flow) or `"state.name" = value` (SI units of the state).
    fn nominals(&self, v: &SV<'_>) -> Result<crate::graph::Nominals, ModelError> {
        use crate::graph::{Domain, Nominals};
        let mut out = Nominals::default();
        for (k, kv) in self.table(v, "[simulation.nominal]")?.iter() {
            let key = k.get_ref().to_string();
            let at = kv.span().start;
            let positive = |x: f64, what: &str| -> Result<f64, ModelError> {
                if x.is_finite() && x > 0.0 {
                    Ok(x)
                } else {
                    Err(self.err(
                        ErrorKind::NonPhysical,
                        at,
                        format!("{what} is {x}: a nominal magnitude must be positive and finite"),
                    ))
                }
            };
            match Domain::parse(&key) {
                Some(d) => {
                    let Some(dims) = d.dimensions() else {
                        return Err(self.err(
                            ErrorKind::Domain,
                            k.span().start,
                            "[simulation.nominal]: signals carry no effort or flow; give a signal block's state its nominal by the state's name in quotes (`\"block.x\" = 1.0`)",
                        ));
                    };
                    let (mut e, mut f) = d.default_nominal();
                    for (fk, fv) in self
                        .table(kv, &format!("[simulation.nominal] {key}"))?
                        .iter()
                    {
                        let what = format!("[simulation.nominal] {key}.{}", fk.get_ref());
                        let (slot, dim) = match fk.get_ref().as_ref() {
                            "effort" => (&mut e, dims[0]),
                            "flow" => (&mut f, dims[1]),
                            other => {
                                return Err(self.err(
                                    ErrorKind::UnknownKey,
                                    fk.span().start,
                                    format!("unknown key '{other}' in [simulation.nominal] {key} (expected effort, flow)"),
                                ))
                            }
                        };
                        let x = match self.value(fv, &what)?.value {
                            Value::Number(x) => x,
                            Value::Text(s) => {
                                crate::units::parse_expecting(&s, dim).map_err(|e| {
                                    self.err(
                                        ErrorKind::Unit,
                                        fv.span().start,
                                        format!("{what}: {e}"),
                                    )
                                })?
                            }
                            _ => {
                                return Err(self.err(
                                    ErrorKind::Type,
                                    fv.span().start,
                                    format!("{what} must be a number or a quantity"),
                                ))
                            }
                        };
                        *slot = positive(x, &what)?;
                    }
                    if out.domains.iter().any(|(dd, _, _)| *dd == d) {
                        return Err(self.err(
                            ErrorKind::Duplicate,
                            k.span().start,
                            format!("[simulation.nominal]: the {d} domain is given twice (under two of its names)"),
                        ));
                    }
                    out.domains.push((d, e, f));
                }
                None => {
                    let what = format!("[simulation.nominal] '{key}'");
                    // a plain number: the state's units depend on its element, which the
                    // reader does not know, so a unit could not be checked
                    let x = match self.value(kv, &what)?.value {
                        Value::Number(x) => x,
                        _ => {
                            return Err(self.err(
                                ErrorKind::Type,
                                at,
                                format!("{what} must be a plain number in the state's SI units (m^3 for a hydraulic volume, Pa s for a hydraulic momentum, ...); a unit cannot be checked here"),
                            ))
                        }
                    };
                    let x = positive(x, &what)?;
                    out.states.push((key, x, self.loc(k.span().start)));
                }
            }
        }
        Ok(out)
    }

    fn number(&self, v: &SV<'_>, what: &str) -> Result<f64, ModelError> {
        match self.value(v, what)?.value {
            Value::Number(x) => Ok(x),
            Value::Text(s) => crate::units::parse_quantity(&s)
                .map(|q| q.value)
                .map_err(|e| self.err(ErrorKind::Unit, v.span().start, format!("{what}: {e}"))),
            _ => Err(self.err(
                ErrorKind::Type,
                v.span().start,
                format!("{what} must be a number"),
            )),
        }
    }

    /// An element, block or component given as a table `{ type = "...", ... }`.
    fn item(
        &self,
        name: &str,
        name_off: usize,
        v: &SV<'_>,
        what: &str,
    ) -> Result<ItemSpec, ModelError> {
        let t = self.table(v, &format!("{what} '{name}'"))?;
        let mut type_name = None;
        let mut type_loc = Loc::default();
        let mut fields = Vec::new();
        for (k, val) in t.iter() {
            let key = k.get_ref().to_string();
            if key == "type" {
                type_name = Some(self.string(val, &format!("type of {what} '{name}'"))?);
                type_loc = self.loc(val.span().start + 1);
            } else {
                fields.push(Field {
                    key: key.clone(),
                    key_loc: self.loc(k.span().start),
                    value: self.value(val, &format!("{what} '{name}', field '{key}'"))?,
                });
            }
        }
        let type_name = type_name.ok_or_else(|| {
            self.err(
                ErrorKind::Missing,
                name_off,
                format!("{what} '{name}' has no 'type'"),
            )
        })?;
        Ok(ItemSpec {
            name: name.to_string(),
            type_name,
            type_loc,
            fields,
            loc: self.loc(name_off),
            component: None,
        })
    }

    fn items(&self, v: &SV<'_>, what: &str, out: &mut Vec<ItemSpec>) -> Result<(), ModelError> {
        let t = self.table(v, &format!("[{what}s]"))?;
        for (k, val) in t.iter() {
            out.push(self.item(k.get_ref(), k.span().start, val, what)?);
        }
        Ok(())
    }

    fn bond_text(&self, s: &str, off: usize, name: Option<String>) -> Result<BondSpec, ModelError> {
        let Some(arrow) = s.find("->") else {
            return Err(self.err(
                ErrorKind::Syntax,
                off,
                format!("bond '{s}' must be written 'from -> to'"),
            ));
        };
        let (a, b) = (&s[..arrow], &s[arrow + 2..]);
        let from = a.trim();
        let to = b.trim();
        if from.is_empty() || to.is_empty() || to.contains("->") {
            return Err(self.err(
                ErrorKind::Syntax,
                off,
                format!("bond '{s}' must be written 'from -> to' with one arrow"),
            ));
        }
        let from_off = off + (a.len() - a.trim_start().len());
        let to_off = off + arrow + 2 + (b.len() - b.trim_start().len());
        Ok(BondSpec {
            name,
            from: from.to_string(),
            from_loc: self.loc(from_off),
            to: to.to_string(),
            to_loc: self.loc(to_off),
        })
    }

    fn bonds(&self, v: &SV<'_>, out: &mut Vec<BondSpec>) -> Result<(), ModelError> {
        match v.get_ref() {
            DeValue::Array(a) => {
                for x in a.iter() {
                    match x.get_ref() {
                        DeValue::String(s) => {
                            out.push(self.bond_text(s, x.span().start + 1, None)?)
                        }
                        DeValue::Table(t) => out.push(self.bond_table(t, x.span().start)?),
                        other => {
                            return Err(self.err(
                                ErrorKind::Type,
                                x.span().start,
                                format!(
                                    "a bond must be a string 'from -> to' or a table, found {}",
                                    other.type_str()
                                ),
                            ))
                        }
                    }
                }
            }
            DeValue::Table(t) => {
                for (k, x) in t.iter() {
                    let s = self.string(x, &format!("bond '{}'", k.get_ref()))?;
                    out.push(self.bond_text(
                        &s,
                        x.span().start + 1,
                        Some(k.get_ref().to_string()),
                    )?);
                }
            }
            other => {
                return Err(self.err(
                    ErrorKind::Type,
                    v.span().start,
                    format!(
                        "'bonds' must be a list or a table, found {}",
                        other.type_str()
                    ),
                ))
            }
        }
        Ok(())
    }

    fn bond_table(&self, t: &DeTable<'_>, off: usize) -> Result<BondSpec, ModelError> {
        let mut from = None;
        let mut to = None;
        let mut name = None;
        for (k, x) in t.iter() {
            match k.get_ref().as_ref() {
                "from" => from = Some((self.string(x, "bond 'from'")?, x.span().start + 1)),
                "to" => to = Some((self.string(x, "bond 'to'")?, x.span().start + 1)),
                "name" => name = Some(self.string(x, "bond 'name'")?),
                other => {
                    return Err(self.err(
                        ErrorKind::UnknownKey,
                        k.span().start,
                        format!("unknown key '{other}' in a bond (expected from, to, name)"),
                    ))
                }
            }
        }
        let (Some((f, fo)), Some((tt, to_))) = (from, to) else {
            return Err(self.err(ErrorKind::Missing, off, "a bond needs 'from' and 'to'"));
        };
        Ok(BondSpec {
            name,
            from: f.trim().to_string(),
            from_loc: self.loc(fo),
            to: tt.trim().to_string(),
            to_loc: self.loc(to_),
        })
    }
}

/// Read a model from TOML text; `file` names it in messages, and submodel types written
/// as paths (`type = "lib/valve.toml"`) and `[model] uses` folders are found relative to
/// its folder. Submodel instances are read and inlined (see [`crate::model::submodel`]).
pub fn read_model_str(file: &str, text: &str) -> Result<ModelSpec, ModelError> {
    let mut spec = parse_model_str(file, text)?;
    super::submodel::inline_top(&mut spec)?;
    Ok(spec)
}

/// Read one model file's text into a [`ModelSpec`] without reading its submodels.
pub(crate) fn parse_model_str(file: &str, text: &str) -> Result<ModelSpec, ModelError> {
    let map = SourceMap::new(file, text);
    let r = Reader { map: &map };
    if text.trim().is_empty() {
        return Err(ModelError::new(
            ErrorKind::Syntax,
            map.loc(0),
            "the model file is empty",
        ));
    }
    guard_text(&map, text)?;
    let doc = DeTable::parse(text).map_err(|e| {
        let off = e.span().map(|s| s.start).unwrap_or(0);
        ModelError::new(
            ErrorKind::Syntax,
            map.loc(off),
            format!("TOML syntax error: {}", e.message().trim()),
        )
    })?;
    let mut spec = ModelSpec {
        file: file.to_string(),
        ..Default::default()
    };
    let mut saw_model = false;
    for (k, v) in doc.get_ref().iter() {
        let key = k.get_ref().as_ref();
        let off = k.span().start;
        match key {
            "model" => {
                saw_model = true;
                for (mk, mv) in r.table(v, "[model]")?.iter() {
                    match mk.get_ref().as_ref() {
                        "name" => spec.name = r.string(mv, "model name")?,
                        "description" => spec.description = r.string(mv, "model description")?,
                        "uses" => spec.interface.uses = r.uses(mv)?,
                        "format" => {
                            let f = r.string(mv, "model format")?;
                            if f != "powerbond-model" {
                                return Err(r.err(
                                    ErrorKind::Version,
                                    mv.span().start,
                                    format!("format '{f}' is not 'powerbond-model'"),
                                ));
                            }
                        }
                        "version" => {
                            let ver = r.number(mv, "format version")?;
                            if ver != FORMAT_VERSION as f64 {
                                return Err(r.err(
                                    ErrorKind::Version,
                                    mv.span().start,
                                    format!(
                                        "model format version {ver} is not supported (this powerbond reads version {FORMAT_VERSION})"
                                    ),
                                ));
                            }
                        }
                        other => {
                            return Err(r.err(
                                ErrorKind::UnknownKey,
                                mk.span().start,
                                format!(
                                    "unknown key '{other}' in [model] (expected name, description, format, version, uses)"
                                ),
                            ))
                        }
                    }
                }
            }
            "parameters" => r.parameters(v, &mut spec)?,
            "ports" => r.ports(v, &mut spec.interface.ports)?,
            "inputs" => r.inputs(v, &mut spec.interface.inputs)?,
            "elements" => r.items(v, "element", &mut spec.elements)?,
            "components" => r.items(v, "component", &mut spec.components)?,
            "signals" => r.items(v, "signal", &mut spec.blocks)?,
            "bonds" => r.bonds(v, &mut spec.bonds)?,
            "outputs" => {
                for (ok, ov) in r.table(v, "[outputs]")?.iter() {
                    let name = ok.get_ref().to_string();
                    spec.outputs.push(OutputSpec {
                        value: r.value(ov, &format!("output '{name}'"))?,
                        name,
                        loc: r.loc(ok.span().start),
                    });
                }
            }
            "simulation" => {
                for (sk, sv) in r.table(v, "[simulation]")?.iter() {
                    let what = format!("simulation setting '{}'", sk.get_ref());
                    match sk.get_ref().as_ref() {
                        "t_start" => spec.sim.t_start = r.number(sv, &what)?,
                        "t_end" => spec.sim.t_end = r.number(sv, &what)?,
                        "dt_out" => spec.sim.dt_out = r.number(sv, &what)?,
                        "rtol" => spec.sim.rtol = r.number(sv, &what)?,
                        "atol" => spec.sim.atol = r.atol(sv, &what)?,
                        "nominal" => spec.sim.nominal = r.nominals(sv)?,
                        "solver" => {
                            let s = r.string(sv, &what)?;
                            if let Err(e) = s.parse::<crate::solve::Method>() {
                                return Err(r.err(
                                    ErrorKind::UnknownName,
                                    sv.span().start,
                                    format!("[simulation] solver: {e}"),
                                ));
                            }
                            spec.sim.solver = s;
                        }
                        other => {
                            return Err(r.err(
                                ErrorKind::UnknownKey,
                                sk.span().start,
                                format!(
                                    "unknown key '{other}' in [simulation] (expected t_start, t_end, dt_out, rtol, atol, nominal, solver)"
                                ),
                            ))
                        }
                    }
                }
                let s = &spec.sim;
                let bad = |m: &str| r.err(ErrorKind::NonPhysical, off, m.to_string());
                if s.t_end <= s.t_start {
                    return Err(bad("[simulation] t_end must be greater than t_start"));
                }
                if s.dt_out <= 0.0 {
                    return Err(bad("[simulation] dt_out must be positive"));
                }
                if !(s.rtol > 0.0 && s.rtol.is_finite()) {
                    return Err(bad("[simulation] rtol must be positive"));
                }
            }
            other => {
                return Err(r.err(
                    ErrorKind::UnknownKey,
                    off,
                    format!(
                        "unknown section '{other}' (expected model, parameters, ports, inputs, elements, components, signals, bonds, outputs, simulation)"
                    ),
                ))
            }
        }
    }
    if !saw_model {
        return Err(ModelError::new(
            ErrorKind::Missing,
            map.loc(0),
            "the file has no [model] section (a model file starts with [model] and a name)",
        ));
    }
    Ok(spec)
}

/// Read a model file from disk.
pub fn read_model_file(path: &std::path::Path) -> Result<ModelSpec, ModelError> {
    let file = path.display().to_string();
    let bytes = read_input_file(path, "cannot read the file")?;
    let text = text_of(&file, &bytes)?;
    read_model_str(&file, text)
}

/// The bytes of a model or experiment file, at most [`MAX_FILE_BYTES`] of them, read by
/// [`crate::io::read_bounded`]: a directory, a FIFO or a device (`/dev/zero`) is refused
/// with an [`ErrorKind::Io`] error, `what: it is a FIFO (named pipe), not a regular file`;
/// a file above the limit is [`ErrorKind::Syntax`], as for text that is too large.
pub fn read_input_file(path: &std::path::Path, what: &str) -> Result<Vec<u8>, ModelError> {
    let place = Loc {
        file: path.display().to_string(),
        line: 0,
        col: 0,
    };
    crate::io::read_bounded(path, MAX_FILE_BYTES as u64).map_err(|e| match e {
        crate::io::ReadError::TooLarge { size, .. } => ModelError::new(
            ErrorKind::Syntax,
            Loc {
                line: 1,
                col: 1,
                ..place
            },
            format!(
                "the file is {}; model and experiment files are limited to {} MB",
                match size {
                    Some(s) => format!("{:.1} MB", s as f64 / 1e6),
                    None => format!("more than {:.1} MB", MAX_FILE_BYTES as f64 / 1e6),
                },
                MAX_FILE_BYTES >> 20
            ),
        ),
        e => ModelError::new(ErrorKind::Io, place, format!("{what}: {}", e.reason())),
    })
}

/// The bytes of a file as text, or an error naming the first byte that is not UTF-8.
pub fn text_of<'a>(file: &str, bytes: &'a [u8]) -> Result<&'a str, ModelError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let good = e.valid_up_to();
        let prefix = std::str::from_utf8(&bytes[..good]).unwrap_or("");
        let map = SourceMap::new(file, prefix);
        ModelError::new(
            ErrorKind::Encoding,
            map.loc(good),
            "the file is not UTF-8 text (binary data?)",
        )
    })
}
