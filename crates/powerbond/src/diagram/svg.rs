//! The SVG renderer: the layered layout of layout-rs, the bond-graph glyphs (labels,
//! half-arrows, causal strokes, highlights) and the legend.

use super::{DiagramError, Direction, Graph, Mark};
use layout::core::base::Orientation;
use layout::core::format::{ClipHandle, RenderBackend};
use layout::core::geometry::Point;
use layout::core::style::StyleAttr;
use layout::std_shapes::shapes::{Arrow, Element, ShapeKind};
use layout::topo::layout::VisualGraph;
use std::collections::HashMap;
use std::fmt::Write as _;

impl Graph {
    /// SVG: layered layout by layout-rs, bond-graph glyphs and legend drawn here.
    pub(super) fn to_svg(&self, dir: Direction) -> Result<String, DiagramError> {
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
    pub(super) fn fill(self) -> Option<&'static str> {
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
