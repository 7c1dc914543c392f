//! Units in the CSV header and the quick plots (`simulate --plot`, `powerbond plot`):
//! valid PNG (signature, size) and SVG (parsed, axis labels with the units known by
//! hand for the model), and the errors with their exit codes (docs/plotting.md).

mod common;
use common::{assert_code, p, run, stderr, temp_dir};
use std::path::{Path, PathBuf};

/// A hydraulic tank filled by a pump through an orifice, with an electrical output named
/// to mislead: `x` is a voltage, `pressure_chamber` a pressure.
const MODEL: &str = r#"
[model]
name = "units_demo"

[parameters]
Q = "10 L/min"
Ch = "1e-9 m^3/Pa"
Rh = "1e10 Pa*s/m^3"
V0 = "12 V"
Rel = "2 kOhm"
K_bare = 3

[elements]
P = { type = "Sf", flow = "Q", domain = "hydraulic" }
N = { type = "0" }
T = { type = "C", C = "Ch" }
O = { type = "R", R = "Rh" }
S = { type = "Se", effort = "V0 * (1 - exp(-t / 0.01[s]))", domain = "electrical" }
L = { type = "1" }
Rl = { type = "R", R = "Rel" }

[bonds]
b1 = "P -> N"
b2 = "N -> T"
b3 = "N -> O"
b4 = "S -> L"
b5 = "L -> Rl"

[outputs]
pressure_chamber = "T.e"
q_out = "O.f"
x = "S.e"
i = "Rl.f"
scaled = "K_bare * T.e"

[simulation]
t_end = 0.1
dt_out = 0.001
"#;

fn model(dir: &Path) -> PathBuf {
    let f = dir.join("units_demo.toml");
    std::fs::write(&f, MODEL).expect("writing the model");
    f
}

/// PNG signature and the IHDR size.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(b.len() > 1000, "{} is too small", path.display());
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&b[12..16], b"IHDR");
    let w = u32::from_be_bytes([b[16], b[17], b[18], b[19]]);
    let h = u32::from_be_bytes([b[20], b[21], b[22], b[23]]);
    (w, h)
}

/// The texts of an SVG file, parsed as XML.
fn svg_texts(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let doc = roxmltree::Document::parse(&text).expect("the SVG is well-formed XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.is_text() && n.parent().is_some_and(|p| p.tag_name().name() == "text"))
        .filter_map(|n| n.text())
        .map(|t| t.trim().to_string())
        .collect()
}

fn has(texts: &[String], want: &str) {
    assert!(
        texts.iter().any(|t| t == want),
        "no text {want:?} in {texts:?}"
    );
}

#[test]
fn simulate_writes_units_in_the_header_from_the_model() {
    let dir = temp_dir("plot-header");
    let csv = dir.join("r.csv");
    let o = run(&["simulate", p(&model(&dir)), "--out", p(&csv), "--quiet"]);
    assert_code(&o, 0, "simulate");
    let text = std::fs::read_to_string(&csv).expect("csv");
    assert_eq!(
        text.lines().next(),
        Some("time [s],pressure_chamber [Pa],q_out [m^3/s],x [V],i [A],scaled")
    );
    // not --quiet: the unknown unit is noted
    let o = run(&["simulate", p(&model(&dir)), "--out", p(&csv)]);
    assert_code(&o, 0, "simulate");
    assert!(
        stderr(&o).contains("the unit of output 'scaled' is not known"),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("'x' is not known"));
    // metrics reads the new header
    let o = run(&["metrics", p(&csv), "--signal", "x"]);
    assert_code(&o, 0, "metrics on a CSV with units");
}

#[test]
fn simulate_plot_png_and_svg() {
    let dir = temp_dir("plot-simulate");
    let m = model(&dir);
    let png = dir.join("look.png");
    let o = run(&[
        "simulate",
        p(&m),
        "--out",
        p(&dir.join("r.csv")),
        "--plot",
        p(&png),
        "--quiet",
    ]);
    assert_code(&o, 0, "simulate --plot png");
    // four units (Pa, m^3/s, V, A) and one without: five panels of 450 px
    assert_eq!(png_size(&png), (1600, 5 * 450));
    let svg = dir.join("look.svg");
    let o = run(&[
        "simulate",
        p(&m),
        "--out",
        p(&dir.join("r.csv")),
        "--plot",
        p(&svg),
        "--quiet",
    ]);
    assert_code(&o, 0, "simulate --plot svg");
    let t = svg_texts(&svg);
    // p = Q Rh (1 - exp(-t / (Rh Ch))), about Q t / Ch = 16.7 kPa at 0.1 s
    has(&t, "pressure pressure_chamber (kPa)");
    has(&t, "flow q_out (L/min)");
    // a column called x that is a voltage: labelled a voltage
    has(&t, "voltage x (V)");
    has(&t, "current i (mA)");
    has(&t, "scaled");
    has(&t, "time t (s)");
    has(&t, "units_demo");
}

#[test]
fn plot_command_draws_columns_by_name() {
    let dir = temp_dir("plot-command");
    let csv = dir.join("r.csv");
    let o = run(&["simulate", p(&model(&dir)), "--out", p(&csv), "--quiet"]);
    assert_code(&o, 0, "simulate");
    let svg = dir.join("two.svg");
    let o = run(&[
        "plot",
        p(&csv),
        "--y",
        "x,pressure_chamber",
        "--out",
        p(&svg),
    ]);
    assert_code(&o, 0, "plot --y");
    let t = svg_texts(&svg);
    has(&t, "voltage x (V)");
    has(&t, "pressure pressure_chamber (kPa)");
    has(&t, "r.csv");
    assert!(
        !t.iter().any(|s| s.contains("current")),
        "only the columns asked for"
    );
    // default: every column, PNG beside the CSV
    let o = run(&["plot", p(&csv)]);
    assert_code(&o, 0, "plot");
    assert_eq!(png_size(&dir.join("r.png")), (1600, 5 * 450));
    // the older header without units reads too (no units on the axes then)
    let old = dir.join("old.csv");
    std::fs::write(&old, "time,y,z\n0,0,1\n0.5,1,2\n1,4,3\n").expect("writing");
    let svg = dir.join("old.svg");
    let o = run(&[
        "plot",
        p(&old),
        "--y",
        "y",
        "--out",
        p(&svg),
        "--title",
        "old one",
    ]);
    assert_code(&o, 0, "plot an old CSV");
    let t = svg_texts(&svg);
    has(&t, "y");
    has(&t, "old one");
}

#[test]
fn plot_errors_have_exit_codes() {
    let dir = temp_dir("plot-errors");
    let csv = dir.join("r.csv");
    let m = model(&dir);
    let o = run(&["simulate", p(&m), "--out", p(&csv), "--quiet"]);
    assert_code(&o, 0, "simulate");
    // an unknown column lists the columns
    let o = run(&[
        "plot",
        p(&csv),
        "--y",
        "x,nope",
        "--out",
        p(&dir.join("a.png")),
    ]);
    assert_code(&o, 2, "unknown column");
    let e = stderr(&o);
    assert!(
        e.contains("no column 'nope'") && e.contains("pressure_chamber, q_out, x, i, scaled"),
        "{e}"
    );
    assert!(!dir.join("a.png").exists());
    // a bad extension, for plot and for simulate (checked before simulating)
    let o = run(&["plot", p(&csv), "--out", p(&dir.join("a.jpg"))]);
    assert_code(&o, 2, "plot to .jpg");
    assert!(stderr(&o).contains(".jpg") && stderr(&o).contains(".png or .svg"));
    let fresh = dir.join("fresh.csv");
    let o = run(&[
        "simulate",
        p(&m),
        "--out",
        p(&fresh),
        "--plot",
        p(&dir.join("b.pdf")),
    ]);
    assert_code(&o, 2, "simulate --plot to .pdf");
    assert!(!fresh.exists(), "nothing simulated");
    // not a result CSV: the line is named
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "time [s],y\n0,1\n0.1,x\n").expect("writing");
    let o = run(&["plot", p(&bad)]);
    assert_code(&o, 2, "bad CSV");
    assert!(stderr(&o).contains("line 3"), "{}", stderr(&o));
    let o = run(&["plot", p(&dir.join("missing.csv"))]);
    assert_code(&o, 2, "missing CSV");
}

/// An experiment on the model with the given `[plot]` section.
fn experiment(dir: &Path, plot: &str) -> PathBuf {
    model(dir);
    let f = dir.join("exp.toml");
    std::fs::write(
        &f,
        format!("[experiment]\nname = \"demo\"\nmodel = \"units_demo.toml\"\n\n[plot]\n{plot}\n"),
    )
    .expect("writing");
    f
}

#[test]
fn plot_kinds_are_checked_with_their_place() {
    let dir = temp_dir("plot-kinds");
    let cases = [
        // (section, message, line:col of the place: the value, the key, or the
        // [plot] header for what the section as a whole lacks)
        (
            "kind = \"bars\"",
            "unknown plot kind 'bars' (expected time, signals, tracking, bode)",
            "6:8",
        ),
        ("kind = \"bode\"", "is for frequency experiments", "5:2"),
        ("kind = \"tracking\"", "needs the response column", "5:2"),
        ("kind = \"signals\"", "needs panels", "5:2"),
        (
            "kind = \"time\"\npanels = [[\"x\"]]",
            "panels belong to kind",
            "5:2",
        ),
        (
            "response = \"x\"\nerror = true",
            "error = true needs a reference",
            "5:2",
        ),
        ("panels = [[]]", "needs at least one column", "6:11"),
        ("colour = \"red\"", "unknown key 'colour' in [plot]", "6:1"),
    ];
    for (section, msg, place) in cases {
        let f = experiment(&dir, section);
        let o = run(&["run", p(&f), "--out", p(&dir.join("out")), "--quiet"]);
        assert_code(&o, 2, section);
        let e = stderr(&o);
        assert!(e.contains(msg), "{section}: {e}");
        assert!(e.contains(&format!("exp.toml:{place}")), "{section}: {e}");
    }
}

#[test]
fn experiment_plots_follow_their_kind() {
    let dir = temp_dir("plot-experiment");
    let out = dir.join("out");
    // time: one panel per unit
    let f = experiment(&dir, "kind = \"time\"");
    let o = run(&["run", p(&f), "--out", p(&out), "--quiet"]);
    assert_code(&o, 0, "kind time");
    assert_eq!(png_size(&out.join("demo.png")), (1600, 5 * 450));
    has(&svg_texts(&out.join("demo.svg")), "voltage x (V)");
    // signals with a labelled panel
    let f = experiment(
        &dir,
        "kind = \"signals\"\npanels = [{ label = \"supply\", columns = [\"x\"] }, [\"i\"]]",
    );
    let o = run(&["run", p(&f), "--out", p(&out), "--quiet"]);
    assert_code(&o, 0, "kind signals");
    assert_eq!(png_size(&out.join("demo.png")), (1600, 1000));
    let t = svg_texts(&out.join("demo.svg"));
    has(&t, "supply (V)");
    has(&t, "current i (mA)");
    // tracking with the error panel: x against a reference of the same unit
    let f = experiment(
        &dir,
        "kind = \"tracking\"\nresponse = \"x\"\nreference = \"x\"\nerror = true\ncontrol = \"scaled\"",
    );
    let o = run(&["run", p(&f), "--out", p(&out), "--quiet"]);
    assert_code(&o, 0, "kind tracking");
    let t = svg_texts(&out.join("demo.svg"));
    has(&t, "voltage (V)");
    has(&t, "error x - x (V)");
    has(&t, "scaled");
    // a column that is not an output
    let f = experiment(&dir, "kind = \"signals\"\npanels = [[\"nope\"]]");
    let o = run(&["run", p(&f), "--out", p(&out), "--quiet"]);
    assert_ne!(o.status.code(), Some(0));
    assert!(
        stderr(&o).contains("'nope' is not an output of the run"),
        "{}",
        stderr(&o)
    );
    assert!(out.join("demo.csv").exists(), "the CSV is written first");
}
