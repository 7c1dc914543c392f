//! Drawing a model's bond graph as SVG or Graphviz DOT text ([`diagram`]), for any
//! front-end (`powerbond diagram`, a notebook, a browser).
//!
//! The drawing is built from what the library already knows: the validated
//! [`Model`] (elements, junctions, bonds with their power direction) and the
//! [`CausalReport`] of the compiled system (the causal stroke of every bond, the storage
//! elements in derivative causality, the algebraic loops). The layered layout (ranks along
//! the power direction, crossing reduction, Brandes-Köpf placement, curved bonds) comes
//! from the pure-Rust `layout-rs` crate; the bond-graph glyphs (labels `kind:name`,
//! half-arrows, causal strokes, highlights, legend) are drawn here.
//!
//! Conventions, also stated in the legend of every SVG:
//! - the half-arrow sits at the end towards which power is positive (the bond's `to`);
//! - the causal stroke sits at the end of the element that *receives* the effort; the
//!   element at the other end sets the effort, and the stroke end sets the flow
//!   (Karnopp, Margolis and Rosenberg);
//! - storage elements in derivative causality are filled orange, elements of algebraic
//!   loops are filled violet.
//!
//! The graphs and the DOT writer are here; the SVG renderer and its legend in `svg`.

use crate::compile::CausalReport;
use crate::graph::Model;
use crate::model::ModelSpec;
use std::collections::HashMap;
use std::fmt::Write as _;

mod svg;

/// Output format of a drawing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics, laid out and drawn by powerbond.
    Svg,
    /// Graphviz DOT, to lay out with `dot -Tsvg` (or any Graphviz tool).
    Dot,
}

/// What the nodes of the drawing are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// Every element and junction of the expanded (flat) bond graph.
    Flat,
    /// One node per component instance (and per element written outside components);
    /// only the bonds between them are drawn.
    Components,
}

/// Direction of the power flow in the drawing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// Left to right.
    Lr,
    /// Top to bottom.
    Tb,
}

/// A word that names no [`Format`], [`Level`] or [`Direction`]; the message lists the
/// words accepted (`level 'flt': expected "flat" or "components"`).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{what} '{given}': expected {expected}")]
pub struct ParseOptionError {
    /// Which option (`level`, `direction`, `format`).
    pub what: &'static str,
    /// The word given.
    pub given: String,
    /// The words accepted, quoted.
    pub expected: &'static str,
}

fn parse_word<T: Copy>(
    s: &str,
    what: &'static str,
    expected: &'static str,
    table: &[(&str, T)],
) -> Result<T, ParseOptionError> {
    table
        .iter()
        .find(|(w, _)| w.eq_ignore_ascii_case(s.trim()))
        .map(|(_, v)| *v)
        .ok_or_else(|| ParseOptionError {
            what,
            given: s.to_string(),
            expected,
        })
}

impl std::str::FromStr for Format {
    type Err = ParseOptionError;
    /// `svg` or `dot` (case ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        parse_word(
            s,
            "format",
            "\"svg\" or \"dot\"",
            &[("svg", Format::Svg), ("dot", Format::Dot)],
        )
    }
}

impl std::str::FromStr for Level {
    type Err = ParseOptionError;
    /// `flat` or `components` (case ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        parse_word(
            s,
            "level",
            "\"flat\" or \"components\"",
            &[("flat", Level::Flat), ("components", Level::Components)],
        )
    }
}

impl std::str::FromStr for Direction {
    type Err = ParseOptionError;
    /// `lr` (left to right) or `tb` (top to bottom), case ignored.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        parse_word(
            s,
            "direction",
            "\"lr\" or \"tb\"",
            &[("lr", Direction::Lr), ("tb", Direction::Tb)],
        )
    }
}

/// A drawing that could not be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DiagramError {
    /// `--expand` names no instance of the model.
    #[error(
        "--expand '{name}': no component or submodel instance of that name (instances: {known})"
    )]
    UnknownInstance {
        /// The name given.
        name: String,
        /// The instances of the model.
        known: String,
    },
    /// The layout engine failed on this graph (DOT output still works).
    #[error("the layout of {0} failed; `--format dot` writes the graph for Graphviz instead")]
    Layout(String),
    /// The graph has more nodes than the SVG layout takes ([`MAX_SVG_NODES`]).
    #[error("the drawing of {title} has {nodes} nodes; the SVG layout is limited to {limit} (its cost grows with the square of the size): draw one node per component (`--level components`) or write DOT (`--format dot`) for Graphviz, which lays out large graphs")]
    TooLarge {
        /// The model's drawing title.
        title: String,
        /// Its nodes.
        nodes: usize,
        /// [`MAX_SVG_NODES`].
        limit: usize,
    },
}

/// Most nodes of an SVG drawing: the layered layout's cost grows about with the square
/// of the nodes (a 200-segment hose line, about 1,050 nodes, takes about 1 s; 2,000 nodes
/// about 4 s), so a larger graph is refused at once rather than laid out for minutes.
/// DOT output has no limit.
pub const MAX_SVG_NODES: usize = 2000;

/// The drawing of `model` (read from `spec`, whose components give the component level)
/// with the causality of `report` (from the compiled system), as SVG or DOT text.
pub fn diagram(
    spec: &ModelSpec,
    model: &Model,
    report: &CausalReport,
    level: Level,
    direction: Direction,
    format: Format,
) -> Result<String, DiagramError> {
    diagram_expanded(spec, model, report, level, &[], direction, format)
}

/// [`diagram`], with the instances named in `expand` opened at the component level: the
/// elements of an opened instance are drawn one by one, its inner instances one node
/// each (`--expand axis`; `--expand axis.valve` opens the inner one). A name that is no
/// instance of the model is an error.
pub fn diagram_expanded(
    spec: &ModelSpec,
    model: &Model,
    report: &CausalReport,
    level: Level,
    expand: &[String],
    direction: Direction,
    format: Format,
) -> Result<String, DiagramError> {
    for x in expand {
        let known = model.elements.iter().any(|e| {
            e.component
                .as_deref()
                .is_some_and(|c| c == x || c.starts_with(&format!("{x}.")))
        });
        if !known {
            let mut names: Vec<&str> = spec.instances.iter().map(|i| i.name.as_str()).collect();
            names.extend(spec.components.iter().map(|c| c.name.as_str()));
            return Err(DiagramError::UnknownInstance {
                name: x.clone(),
                known: names.join(", "),
            });
        }
    }
    let g = match level {
        Level::Flat => Graph::flat(model, report),
        Level::Components => Graph::components(spec, model, report, expand),
    };
    match format {
        Format::Dot => Ok(g.to_dot(direction)),
        Format::Svg if g.nodes.len() > MAX_SVG_NODES => Err(DiagramError::TooLarge {
            title: g.title.clone(),
            nodes: g.nodes.len(),
            limit: MAX_SVG_NODES,
        }),
        Format::Svg => g.to_svg(direction),
    }
}

/// How a node is highlighted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Mark {
    /// A storage element in derivative causality (or a component holding one).
    derivative: bool,
    /// An element of an algebraic loop (or a component holding one).
    algebraic: bool,
}

/// A node of the drawing.
#[derive(Clone, Debug)]
struct Node {
    /// `kind:name` (`C:C_A`, `0:pA`, `servovalve:valve`).
    label: String,
    /// 0- or 1-junction (drawn bold, without a frame).
    junction: bool,
    mark: Mark,
}

/// A bond of the drawing, power positive from `from` to `to` (node indices).
#[derive(Clone, Debug)]
struct Edge {
    name: String,
    from: usize,
    to: usize,
    /// The causal stroke is at the `to` end (else at the `from` end); `None`: no stroke
    /// known.
    stroke_at_to: Option<bool>,
    /// Text next to the bond (component level: the ports it joins).
    label: String,
}

/// The graph to draw.
#[derive(Clone, Debug)]
struct Graph {
    title: String,
    nodes: Vec<Node>,
    edges: Vec<Edge>,
}

fn marks(report: &CausalReport) -> HashMap<&str, Mark> {
    let mut m: HashMap<&str, Mark> = HashMap::new();
    for d in &report.derivative {
        m.entry(d.as_str()).or_default().derivative = true;
    }
    for l in &report.loops {
        for e in &l.elements {
            let k = m.entry(e.as_str()).or_default();
            if l.derivative {
                k.derivative = true;
            } else {
                k.algebraic = true;
            }
        }
    }
    m
}

impl Graph {
    /// Every element and junction of the flat graph.
    fn flat(model: &Model, report: &CausalReport) -> Graph {
        let marks = marks(report);
        let nodes = model
            .elements
            .iter()
            .map(|e| Node {
                label: format!("{}:{}", e.kind.type_name(), e.name),
                junction: e.kind.is_junction(),
                mark: marks.get(e.name.as_str()).copied().unwrap_or_default(),
            })
            .collect();
        let strokes: HashMap<&str, &str> = report
            .strokes
            .iter()
            .map(|s| (s.bond.as_str(), s.stroke_at.as_str()))
            .collect();
        let edges = model
            .bonds
            .iter()
            .map(|b| Edge {
                name: b.name.clone(),
                from: b.from,
                to: b.to,
                stroke_at_to: strokes
                    .get(b.name.as_str())
                    .map(|at| *at == model.elements[b.to].name),
                label: String::new(),
            })
            .collect();
        Graph {
            title: model.name.clone(),
            nodes,
            edges,
        }
    }

    /// One node per component instance and per element outside components.
    fn components(
        spec: &ModelSpec,
        model: &Model,
        report: &CausalReport,
        expand: &[String],
    ) -> Graph {
        let marks = marks(report);
        let mut index: HashMap<String, usize> = HashMap::new();
        let mut nodes: Vec<Node> = Vec::new();
        // Group of each element: its node index.
        let mut group = Vec::with_capacity(model.elements.len());
        for e in &model.elements {
            // the instance drawn as one node (None: the element itself)
            let inst: Option<String> = e.component.as_deref().and_then(|c| {
                let open = expand
                    .iter()
                    .filter(|x| c == x.as_str() || c.starts_with(&format!("{x}.")))
                    .max_by_key(|x| x.len());
                match open {
                    Some(x) if c == x.as_str() => None,
                    Some(x) => {
                        let seg = c[x.len() + 1..].split('.').next().unwrap_or("");
                        Some(format!("{x}.{seg}"))
                    }
                    None => Some(c.split('.').next().unwrap_or(c).to_string()),
                }
            });
            let key = inst.clone().unwrap_or_else(|| e.name.clone());
            let k = *index.entry(key.clone()).or_insert_with(|| {
                let label = match &inst {
                    Some(c) => {
                        let ty = spec
                            .instances
                            .iter()
                            .find(|x| &x.name == c)
                            .map(|x| x.type_name.as_str())
                            .or_else(|| {
                                spec.components
                                    .iter()
                                    .find(|x| &x.name == c)
                                    .map(|x| x.type_name.as_str())
                            })
                            .unwrap_or("component");
                        format!("{ty}:{c}")
                    }
                    None => format!("{}:{}", e.kind.type_name(), e.name),
                };
                nodes.push(Node {
                    label,
                    junction: inst.is_none() && e.kind.is_junction(),
                    mark: Mark::default(),
                });
                nodes.len() - 1
            });
            if let Some(m) = marks.get(e.name.as_str()) {
                nodes[k].mark.derivative |= m.derivative;
                nodes[k].mark.algebraic |= m.algebraic;
            }
            group.push(k);
        }
        let strokes: HashMap<&str, &str> = report
            .strokes
            .iter()
            .map(|s| (s.bond.as_str(), s.stroke_at.as_str()))
            .collect();
        let written: HashMap<&str, (&str, &str)> = spec
            .bonds
            .iter()
            .filter_map(|b| Some((b.name.as_deref()?, (b.from.as_str(), b.to.as_str()))))
            .collect();
        let mut edges = Vec::new();
        for b in &model.bonds {
            let (gf, gt) = (group[b.from], group[b.to]);
            if gf == gt {
                continue;
            }
            let stroke_at_to = strokes.get(b.name.as_str()).map(|at| {
                model
                    .element_index(at)
                    .map(|k| group[k] == gt)
                    .unwrap_or(false)
            });
            // The ports as written ("valve.A -> cyl.A" gives "A → A").
            let label = match written.get(b.name.as_str()) {
                Some((f, t)) => format!("{} → {}", port_of(f), port_of(t)),
                None => String::new(),
            };
            edges.push(Edge {
                name: b.name.clone(),
                from: gf,
                to: gt,
                stroke_at_to,
                label,
            });
        }
        Graph {
            title: format!("{} (components)", model.name),
            nodes,
            edges,
        }
    }

    /// Graphviz DOT.
    fn to_dot(&self, dir: Direction) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "// {}: bond graph drawn by powerbond",
            crate::io::escape::comment(&self.title)
        );
        let _ = writeln!(
            s,
            "// half-arrow: positive power direction; tee: causal stroke at the element \
             that receives the effort"
        );
        let _ = writeln!(s, "// orange: derivative causality; violet: algebraic loop");
        let _ = writeln!(s, "digraph {} {{", dot_quote(&self.title));
        let _ = writeln!(
            s,
            "  rankdir={};",
            match dir {
                Direction::Lr => "LR",
                Direction::Tb => "TB",
            }
        );
        let _ = writeln!(
            s,
            "  node [shape=box, style=\"rounded\", fontname=\"Helvetica\", fontsize=11];"
        );
        let _ = writeln!(s, "  edge [fontname=\"Helvetica\", fontsize=9, dir=both];");
        for (k, n) in self.nodes.iter().enumerate() {
            let mut attrs = vec![format!("label={}", dot_quote(&n.label))];
            if n.junction {
                attrs.push("shape=plaintext".into());
                attrs.push("fontname=\"Helvetica-Bold\"".into());
            }
            if let Some(fill) = n.mark.fill() {
                attrs.push(format!("style=\"rounded,filled\", fillcolor=\"{fill}\""));
            }
            let _ = writeln!(s, "  n{k} [{}];", attrs.join(", "));
        }
        for e in &self.edges {
            let (head, tail) = match e.stroke_at_to {
                Some(true) => ("teelvee", "none"),
                Some(false) => ("lvee", "tee"),
                None => ("lvee", "none"),
            };
            let mut attrs = vec![
                format!("arrowhead={head}"),
                format!("arrowtail={tail}"),
                format!("tooltip={}", dot_quote(&e.name)),
            ];
            if !e.label.is_empty() {
                attrs.push(format!("label={}", dot_quote(&e.label)));
            }
            let _ = writeln!(s, "  n{} -> n{} [{}];", e.from, e.to, attrs.join(", "));
        }
        s.push_str("}\n");
        s
    }
}

/// The port part of a bond end as written (`valve.A` → `A`; `S0` → `S0`).
fn port_of(end: &str) -> &str {
    end.rsplit_once('.').map(|(_, p)| p).unwrap_or(end)
}

/// A quoted DOT string ([`crate::io::dot_string`]).
fn dot_quote(t: &str) -> String {
    format!("\"{}\"", crate::io::dot_string(t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_parse_and_name_the_accepted_words() {
        assert_eq!("svg".parse::<Format>(), Ok(Format::Svg));
        assert_eq!("DOT".parse::<Format>(), Ok(Format::Dot));
        assert_eq!("components".parse::<Level>(), Ok(Level::Components));
        assert_eq!("flat".parse::<Level>(), Ok(Level::Flat));
        assert_eq!("tb".parse::<Direction>(), Ok(Direction::Tb));
        let e = "flt".parse::<Level>().unwrap_err().to_string();
        assert_eq!(e, "level 'flt': expected \"flat\" or \"components\"");
        let e = "png".parse::<Format>().unwrap_err().to_string();
        assert_eq!(e, "format 'png': expected \"svg\" or \"dot\"");
        assert!("up".parse::<Direction>().is_err());
    }
}
