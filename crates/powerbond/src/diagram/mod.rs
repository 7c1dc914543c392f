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
//! One idea drawn whole (graph, DOT writer, SVG renderer, legend), hence a little over the
//! usual file length.

use crate::compile::CausalReport;
use crate::graph::Model;
use crate::model::ModelSpec;
use layout::core::base::Orientation;
use layout::core::format::{ClipHandle, RenderBackend};
use layout::core::geometry::Point;
use layout::core::style::StyleAttr;
use layout::std_shapes::shapes::{Arrow, Element, ShapeKind};
use layout::topo::layout::VisualGraph;
use std::collections::HashMap;
use std::fmt::Write as _;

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

/// A drawing that could not be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DiagramError {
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
    let g = match level {
        Level::Flat => Graph::flat(model, report),
        Level::Components => Graph::components(spec, model, report),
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
    fn components(spec: &ModelSpec, model: &Model, report: &CausalReport) -> Graph {
        let marks = marks(report);
        let mut index: HashMap<String, usize> = HashMap::new();
        let mut nodes: Vec<Node> = Vec::new();
        // Group of each element: its node index.
        let mut group = Vec::with_capacity(model.elements.len());
        for e in &model.elements {
            let key = e.component.clone().unwrap_or_else(|| e.name.clone());
            let k = *index.entry(key.clone()).or_insert_with(|| {
                let label = match &e.component {
                    Some(c) => {
                        let ty = spec
                            .components
                            .iter()
                            .find(|x| &x.name == c)
                            .map(|x| x.type_name.as_str())
                            .unwrap_or("component");
                        format!("{ty}:{c}")
                    }
                    None => format!("{}:{}", e.kind.type_name(), e.name),
                };
                nodes.push(Node {
                    label,
                    junction: e.component.is_none() && e.kind.is_junction(),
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

    /// SVG: layered layout by layout-rs, bond-graph glyphs and legend drawn here.
    fn to_svg(&self, dir: Direction) -> Result<String, DiagramError> {
        let orientation = match dir {
            Direction::Lr => Orientation::LeftToRight,
            Direction::Tb => Orientation::TopToBottom,
        };
        let mut vg = VisualGraph::new(orientation);
        let mut handles = Vec::with_capacity(self.nodes.len());
        for (k, n) in self.nodes.iter().enumerate() {
            let look = StyleAttr::new(
                layout::core::color::Color::fast("black"),
                1,
                None,
                4,
                FONT_LAYOUT,
            );
            let el = Element::create_with_properties(
                ShapeKind::new_box(&n.label),
                look,
                orientation,
                Point::new(text_width(&n.label, FONT_LABEL) + 16.0, 24.0),
                format!("n{k}"),
            );
            handles.push(vg.add_node(el));
        }
        for (k, e) in self.edges.iter().enumerate() {
            let arrow = Arrow::simple_with_properties(&e.label, format!("e{k}"));
            vg.add_edge(arrow, handles[e.from], handles[e.to]);
        }
        let mut rec = Recorder::default();
        // layout-rs checks its own invariants with assertions; report a failure of the
        // layout as an error rather than a crash. The process's panic hook is left alone
        // (swapping it would be process-wide, racing other threads of a library user):
        // such a panic's message goes to standard error as any panic's would.
        let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
            vg.do_it(false, false, false, &mut rec);
            rec
        }));
        let rec = run.map_err(|_| DiagramError::Layout(self.title.clone()))?;
        Ok(self.render(&rec))
    }

    fn render(&self, rec: &Recorder) -> String {
        // Bounding box of the nodes and bonds.
        let mut lo = Point::new(f64::INFINITY, f64::INFINITY);
        let mut hi = Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        let mut grow = |p: Point| {
            lo = Point::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Point::new(hi.x.max(p.x), hi.y.max(p.y));
        };
        for (xy, size) in rec.boxes.values() {
            grow(*xy);
            grow(xy.add(*size));
        }
        for path in rec.paths.values() {
            for (a, b) in path {
                grow(*a);
                grow(*b);
            }
        }
        for (xy, t) in &rec.texts {
            let w = text_width(t, FONT_LABEL);
            grow(Point::new(xy.x - w / 2.0, xy.y - FONT_LABEL));
            grow(Point::new(xy.x + w / 2.0, xy.y + FONT_LABEL));
        }
        if !lo.x.is_finite() {
            lo = Point::new(0.0, 0.0);
            hi = Point::new(100.0, 50.0);
        }
        let margin = 20.0;
        let legend = Legend::new(self);
        let shift = Point::new(margin - lo.x, margin + TITLE_H - lo.y);
        let graph_w = hi.x - lo.x;
        let width = (graph_w + 2.0 * margin).max(legend.width + 2.0 * margin);
        let graph_bottom = hi.y - lo.y + margin + TITLE_H;
        let height = graph_bottom + margin + legend.height + margin;

        let mut s = String::new();
        let _ = writeln!(
            s,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" \
             width=\"{width:.0}\" height=\"{height:.0}\" viewBox=\"0 0 {width:.0} {height:.0}\" \
             font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">"
        );
        let _ = writeln!(
            s,
            "<title>{}</title>\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>",
            xml(&self.title)
        );
        let _ = writeln!(
            s,
            "<text x=\"{margin}\" y=\"{:.1}\" font-size=\"15\" font-weight=\"bold\">{}</text>",
            margin + 12.0,
            xml(&self.title)
        );
        // Bonds first, nodes on top so the bonds end at their frames.
        s.push_str("<g id=\"bonds\" fill=\"none\" stroke=\"black\" stroke-width=\"1.4\">\n");
        for (k, e) in self.edges.iter().enumerate() {
            let Some(path) = rec.paths.get(&k) else {
                continue;
            };
            let path: Vec<(Point, Point)> = path
                .iter()
                .map(|(a, b)| (a.add(shift), b.add(shift)))
                .collect();
            let (Some(start), Some(end)) = (path.first(), path.last()) else {
                continue;
            };
            if path.len() < 2 {
                continue;
            }
            // Which end of the drawn path is the bond's `from`? (layout-rs may reverse edges
            // to make the graph acyclic.)
            let from_c = rec.center(e.from).map(|c| c.add(shift));
            let to_c = rec.center(e.to).map(|c| c.add(shift));
            let forward = match (from_c, to_c) {
                (Some(f), Some(t)) => {
                    start.0.distance_to(f) + end.1.distance_to(t)
                        <= start.0.distance_to(t) + end.1.distance_to(f)
                }
                _ => true,
            };
            // End points and unit directions pointing out of the path at each end.
            let (p_start, d_start) = (start.0, unit(start.0.sub(start.1)));
            let (p_end, d_end) = (end.1, unit(end.1.sub(end.0)));
            let (p_to, d_to, p_from, d_from) = if forward {
                (p_end, d_end, p_start, d_start)
            } else {
                (p_start, d_start, p_end, d_end)
            };
            let _ = writeln!(s, "<g class=\"bond\" id=\"bond-{}\">", xml_id(&e.name));
            let _ = writeln!(s, "<title>{}</title>", xml(&e.name));
            let _ = write!(
                s,
                "<path d=\"M {:.1} {:.1} C {:.1} {:.1}, {:.1} {:.1}, {:.1} {:.1}",
                path[0].0.x,
                path[0].0.y,
                path[0].1.x,
                path[0].1.y,
                path[1].0.x,
                path[1].0.y,
                path[1].1.x,
                path[1].1.y
            );
            for p in path.iter().skip(2) {
                let _ = write!(s, " S {:.1} {:.1}, {:.1} {:.1}", p.0.x, p.0.y, p.1.x, p.1.y);
            }
            s.push_str("\"/>\n");
            // Half-arrow at the power target: one barb, on the left of the direction of
            // travel as seen on the page (above a bond drawn left to right).
            let n = Point::new(d_to.y, -d_to.x);
            let barb = p_to.sub(d_to.scale(11.0)).add(n.scale(7.0));
            let _ = writeln!(
                s,
                "<path class=\"half-arrow\" d=\"M {:.1} {:.1} L {:.1} {:.1}\"/>",
                p_to.x, p_to.y, barb.x, barb.y
            );
            // Causal stroke across the bond at the end that receives the effort.
            if let Some(at_to) = e.stroke_at_to {
                let (p, d) = if at_to {
                    (p_to, d_to)
                } else {
                    (p_from, d_from)
                };
                let n = Point::new(-d.y, d.x);
                let a = p.add(n.scale(7.0));
                let b = p.sub(n.scale(7.0));
                let _ = writeln!(
                    s,
                    "<path class=\"causal-stroke\" stroke-width=\"2.2\" d=\"M {:.1} {:.1} L {:.1} {:.1}\"/>",
                    a.x, a.y, b.x, b.y
                );
            }
            s.push_str("</g>\n");
        }
        s.push_str("</g>\n");
        // Bond labels placed by the layout.
        if !rec.texts.is_empty() {
            s.push_str(
                "<g id=\"bond-labels\" font-size=\"10\" fill=\"#444\" text-anchor=\"middle\">\n",
            );
            for (xy, t) in &rec.texts {
                // Above the bond that passes through the label's place.
                let p = xy.add(shift).add(Point::new(0.0, -8.0));
                let _ = writeln!(
                    s,
                    "<text x=\"{:.1}\" y=\"{:.1}\" dominant-baseline=\"middle\">{}</text>",
                    p.x,
                    p.y,
                    xml(t)
                );
            }
            s.push_str("</g>\n");
        }
        s.push_str("<g id=\"nodes\" text-anchor=\"middle\">\n");
        for (k, n) in self.nodes.iter().enumerate() {
            let Some((xy, size)) = rec.boxes.get(&k) else {
                continue;
            };
            let xy = xy.add(shift);
            let c = xy.add(size.scale(0.5));
            let class = match (n.mark.derivative, n.mark.algebraic) {
                (true, true) => "node derivative algebraic",
                (true, false) => "node derivative",
                (false, true) => "node algebraic",
                (false, false) => "node",
            };
            let _ = writeln!(s, "<g class=\"{class}\" id=\"node-{k}\">");
            let (fill, stroke) = match (n.mark.fill(), n.junction) {
                (Some(f), _) => (f, "#555"),
                (None, true) => ("white", "none"),
                (None, false) => ("white", "#999"),
            };
            let _ = writeln!(
                s,
                "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" rx=\"5\" fill=\"{fill}\" stroke=\"{stroke}\"/>",
                xy.x, xy.y, size.x, size.y
            );
            let weight = if n.junction {
                " font-weight=\"bold\""
            } else {
                ""
            };
            let _ = writeln!(
                s,
                "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"{FONT_LABEL}\" dominant-baseline=\"central\"{weight}>{}</text>",
                c.x,
                c.y,
                xml(&n.label)
            );
            s.push_str("</g>\n");
        }
        s.push_str("</g>\n");
        legend.write(&mut s, margin, graph_bottom + margin);
        s.push_str("</svg>\n");
        s
    }
}

impl Mark {
    fn fill(self) -> Option<&'static str> {
        match (self.derivative, self.algebraic) {
            (true, true) => Some("#f2b8a0"),
            (true, false) => Some(COLOR_DERIVATIVE),
            (false, true) => Some(COLOR_ALGEBRAIC),
            (false, false) => None,
        }
    }
}

const COLOR_DERIVATIVE: &str = "#ffc971";
const COLOR_ALGEBRAIC: &str = "#d9b8f0";
/// Font size the layout reserves per character (layout-rs counts every character as a
/// square of this size).
const FONT_LAYOUT: usize = 8;
/// Font size of the node labels as drawn.
const FONT_LABEL: f64 = 12.0;
const TITLE_H: f64 = 24.0;

/// The legend box below the graph.
struct Legend {
    lines: Vec<(&'static str, String)>,
    width: f64,
    height: f64,
}

impl Legend {
    fn new(g: &Graph) -> Legend {
        let mut lines = vec![
            (
                "half",
                "half-arrow: the end towards which power (effort × flow) is positive".to_string(),
            ),
            (
                "stroke",
                "causal stroke: at the element that receives the effort; the other end sets \
                 the effort, the stroke end sets the flow"
                    .to_string(),
            ),
        ];
        if g.nodes.iter().any(|n| n.mark.derivative) {
            lines.push((
                "derivative",
                "storage element in derivative causality (eliminated, no state of its own)".into(),
            ));
        }
        if g.nodes.iter().any(|n| n.mark.algebraic) {
            lines.push((
                "algebraic",
                "element of an algebraic loop (solved exactly or by Newton)".into(),
            ));
        }
        lines.push((
            "",
            "labels: kind:name (Se, Sf, C, I, R, TF, GY; 0 and 1 junctions; component type:instance)"
                .into(),
        ));
        let width = lines
            .iter()
            .map(|(_, t)| 60.0 + text_width(t, 11.0))
            .fold(0.0, f64::max)
            + 20.0;
        let height = 24.0 + 20.0 * lines.len() as f64;
        Legend {
            lines,
            width,
            height,
        }
    }

    fn write(&self, s: &mut String, x: f64, y: f64) {
        let _ = writeln!(
            s,
            "<g id=\"legend\" font-size=\"11\">\n<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"#fafafa\" stroke=\"#bbb\"/>",
            self.width, self.height
        );
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-weight=\"bold\">Legend</text>",
            x + 10.0,
            y + 16.0
        );
        for (k, (glyph, text)) in self.lines.iter().enumerate() {
            let yy = y + 36.0 + 20.0 * k as f64;
            let (x0, x1) = (x + 12.0, x + 46.0);
            match *glyph {
                "half" => {
                    let _ = writeln!(
                        s,
                        "<path d=\"M {x0:.1} {yy:.1} L {x1:.1} {yy:.1} M {x1:.1} {yy:.1} L {:.1} {:.1}\" stroke=\"black\" stroke-width=\"1.4\" fill=\"none\"/>",
                        x1 - 11.0,
                        yy - 7.0
                    );
                }
                "stroke" => {
                    let _ = writeln!(
                        s,
                        "<path d=\"M {x0:.1} {yy:.1} L {x1:.1} {yy:.1} M {x1:.1} {:.1} L {x1:.1} {:.1}\" stroke=\"black\" stroke-width=\"1.4\" fill=\"none\"/>",
                        yy - 7.0,
                        yy + 7.0
                    );
                }
                "derivative" | "algebraic" => {
                    let fill = if *glyph == "derivative" {
                        COLOR_DERIVATIVE
                    } else {
                        COLOR_ALGEBRAIC
                    };
                    let _ = writeln!(
                        s,
                        "<rect x=\"{x0:.1}\" y=\"{:.1}\" width=\"34\" height=\"14\" rx=\"4\" fill=\"{fill}\" stroke=\"#555\"/>",
                        yy - 7.0
                    );
                }
                _ => {}
            }
            let _ = writeln!(
                s,
                "<text x=\"{:.1}\" y=\"{yy:.1}\" dominant-baseline=\"central\">{}</text>",
                x + 58.0,
                xml(text)
            );
        }
        s.push_str("</g>\n");
    }
}

/// Collects what layout-rs draws: node frames (by the node index in their properties),
/// bond paths (by the bond index) and free texts (bond labels).
#[derive(Default)]
struct Recorder {
    boxes: HashMap<usize, (Point, Point)>,
    paths: HashMap<usize, Vec<(Point, Point)>>,
    texts: Vec<(Point, String)>,
    centers: Vec<Point>,
}

impl Recorder {
    fn center(&self, node: usize) -> Option<Point> {
        self.boxes
            .get(&node)
            .map(|(xy, size)| xy.add(size.scale(0.5)))
    }
}

impl RenderBackend for Recorder {
    fn draw_rect(
        &mut self,
        xy: Point,
        size: Point,
        _look: &StyleAttr,
        properties: Option<String>,
        _clip: Option<ClipHandle>,
    ) {
        if let Some(k) = properties
            .as_deref()
            .and_then(|p| p.strip_prefix('n'))
            .and_then(|k| k.parse().ok())
        {
            self.boxes.insert(k, (xy, size));
            self.centers.push(xy.add(size.scale(0.5)));
        }
    }

    fn draw_line(&mut self, _: Point, _: Point, _: &StyleAttr, _: Option<String>) {}

    fn draw_circle(&mut self, _: Point, _: Point, _: &StyleAttr, _: Option<String>) {}

    fn draw_text(&mut self, xy: Point, text: &str, _look: &StyleAttr) {
        // Node labels are drawn at the node centres (and redrawn here from the graph);
        // the other texts are the bond labels the layout placed on connector nodes.
        if text.is_empty() || self.centers.iter().any(|c| c.distance_to(xy) < 0.5) {
            return;
        }
        self.texts.push((xy, text.to_string()));
    }

    fn draw_arrow(
        &mut self,
        path: &[(Point, Point)],
        _dashed: bool,
        _head: (bool, bool),
        _look: &StyleAttr,
        properties: Option<String>,
        _text: &str,
    ) {
        if let Some(k) = properties
            .as_deref()
            .and_then(|p| p.strip_prefix('e'))
            .and_then(|k| k.parse().ok())
        {
            self.paths.insert(k, path.to_vec());
        }
    }

    fn create_clip(&mut self, _: Point, _: Point, _: usize) -> ClipHandle {
        0
    }
}

/// The port part of a bond end as written (`valve.A` → `A`; `S0` → `S0`).
fn port_of(end: &str) -> &str {
    end.rsplit_once('.').map(|(_, p)| p).unwrap_or(end)
}

fn unit(v: Point) -> Point {
    let l = v.length();
    if l > 1e-9 {
        v.scale(1.0 / l)
    } else {
        Point::new(1.0, 0.0)
    }
}

/// Approximate width of a text in a sans-serif font (px).
fn text_width(t: &str, font: f64) -> f64 {
    t.chars().count() as f64 * font * 0.58
}

/// SVG text and attribute values ([`crate::io::xml_text`]: entities, control characters
/// escaped).
fn xml(t: &str) -> String {
    crate::io::xml_text(t).into_owned()
}

/// A string usable as an XML id (letters, digits, `-`, `_`, `.`).
fn xml_id(t: &str) -> String {
    t.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// A quoted DOT string ([`crate::io::dot_string`]).
fn dot_quote(t: &str) -> String {
    format!("\"{}\"", crate::io::dot_string(t))
}
