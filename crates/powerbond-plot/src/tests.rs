//! Tests of the renderer and the builders.

use super::*;

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("powerbond-plot-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// PNG signature and IHDR size.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.len() > 33, "PNG too short");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

fn write_both(fig: &Figure, name: &str) -> (Vec<u8>, String) {
    let dir = tmp_dir(name);
    let png_path = dir.join(format!("{name}.png"));
    let svg_path = dir.join(format!("{name}.svg"));
    write_png(fig, &png_path).unwrap();
    write_svg(fig, &svg_path).unwrap();
    let png = std::fs::read(&png_path).unwrap();
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    if let Ok(out) = std::env::var("PLOT_SAMPLES") {
        let out = PathBuf::from(out);
        std::fs::create_dir_all(&out).unwrap();
        std::fs::copy(&png_path, out.join(format!("{name}.png"))).unwrap();
        std::fs::copy(&svg_path, out.join(format!("{name}.svg"))).unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
    (png, svg)
}

/// The text contents of the SVG's `<text>` elements.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_string())
        })
        .collect()
}

fn svg_has(svg: &str, text: &str) {
    let texts = svg_texts(svg);
    assert!(
        texts.iter().any(|t| t == text),
        "SVG lacks text {text:?}; it has {texts:?}"
    );
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

#[test]
fn tracking_png_and_svg() {
    let t = linspace(0.0, 2.0, 2001);
    let r: Vec<f64> = t
        .iter()
        .map(|&t| if t < 0.2 { 0.0 } else { 0.02 })
        .collect();
    let x: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 0.2 {
                0.0
            } else {
                let s = t - 0.2;
                0.02 * (1.0 - (-s / 0.05).exp() * (s * 40.0).cos())
            }
        })
        .collect();
    let u: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 0.2 {
                0.0
            } else {
                (0.9 * (-(t - 0.2) / 0.04).exp()).clamp(-1.0, 1.0)
            }
        })
        .collect();
    let sig = |name, unit, values| Signal { name, unit, values };
    let fig = tracking(
        "Position step response",
        &t,
        sig("x", "m", &x),
        Some(sig("r", "m", &r)),
        Some(sig("u", "", &u)),
        true,
    );
    assert_eq!(fig.panels.len(), 3);
    let (png, svg) = write_both(&fig, "tracking");
    assert_eq!(png_size(&png), (DEFAULT_WIDTH, 1350));
    assert!(svg.starts_with("<svg"));
    assert!(svg.contains(r#"width="1600""#) && svg.contains(r#"height="1350""#));
    // labels from the units: m is a position, rescaled to mm
    svg_has(&svg, "position (mm)");
    svg_has(&svg, "error r - x (mm)");
    svg_has(&svg, "u");
    svg_has(&svg, "time t (s)");
    svg_has(&svg, "Position step response");
    // the error panel is reference - response, in the response's scale
    let e = &fig.panels[1].series[0];
    for k in [0, 500, 1000, 2000] {
        assert!((e.y[k] - (r[k] - x[k]) * 1e3).abs() < 1e-9, "{k}");
    }
}

#[test]
fn bode_png_and_svg() {
    let f: Vec<f64> = (0..400)
        .map(|i| 10f64.powf(-1.0 + 4.0 * i as f64 / 399.0))
        .collect();
    let wn = 2.0 * std::f64::consts::PI * 35.0;
    let zeta = 0.2;
    let (mut mag, mut ph) = (Vec::new(), Vec::new());
    for &fi in &f {
        let w = 2.0 * std::f64::consts::PI * fi;
        let re = 1.0 - (w / wn).powi(2);
        let im = 2.0 * zeta * w / wn;
        // Integrator times second-order lag.
        let m = 1.0 / ((w / 10.0) * (re * re + im * im).sqrt());
        mag.push(20.0 * m.log10());
        ph.push(-90.0 - im.atan2(re).to_degrees());
    }
    let fig = bode(
        "Valve-cylinder open loop",
        &f,
        &mag,
        &ph,
        &[(35.0, "ω_V = 35 Hz")],
    );
    let (png, svg) = write_both(&fig, "bode");
    assert_eq!(png_size(&png), (1600, 1000));
    svg_has(&svg, "magnitude (dB)");
    svg_has(&svg, "phase (deg)");
    svg_has(&svg, "frequency f (Hz)");
    svg_has(&svg, "ω_V = 35 Hz");
    // Decade tick labels on the log axis.
    svg_has(&svg, "0.1");
    svg_has(&svg, "1000");
}

#[test]
fn time_panels_group_by_unit() {
    let t = linspace(0.0, 0.05, 501);
    let p1: Vec<f64> = t.iter().map(|&t| 1e7 + 5e6 * (t * 300.0).sin()).collect();
    let p2: Vec<f64> = t.iter().map(|&t| 8e6 - 3e6 * (t * 300.0).cos()).collect();
    let q: Vec<f64> = t.iter().map(|&t| 1e-4 * (t * 200.0).sin()).collect();
    let v: Vec<f64> = t.iter().map(|&t| 0.03 * t).collect();
    let sig = |name, unit, values| Signal { name, unit, values };
    let fig = time_panels(
        "Chamber pressures",
        &t,
        &[
            sig("p_A", "Pa", &p1),
            sig("Q_A", "m^3/s", &q),
            sig("p_B", "Pa", &p2),
            // a column called x that is a voltage
            sig("x", "V", &v),
        ],
    );
    assert_eq!(fig.panels.len(), 3);
    assert_eq!(fig.panels[0].series.len(), 2);
    let (png, svg) = write_both(&fig, "time_panels");
    assert_eq!(png_size(&png), (1600, 1350));
    svg_has(&svg, "pressure (MPa)");
    svg_has(&svg, "flow Q_A (L/min)");
    svg_has(&svg, "voltage x (mV)");
    svg_has(&svg, "time t (ms)");
    svg_has(&svg, "p_A");
    svg_has(&svg, "p_B");
}

#[test]
fn odd_data_never_panics() {
    let nan = f64::NAN;
    let sig = |name, unit, values| Signal { name, unit, values };
    let c = vec![1e5; 3];
    let z = vec![0.0; 3];
    let cases: Vec<(&str, Figure)> = vec![
        (
            "empty",
            tracking("empty", &[], sig("x", "m", &[]), None, None, false),
        ),
        (
            "nan",
            tracking(
                "nan",
                &[0.0, 1.0, 2.0, 3.0, 4.0],
                sig("x", "m", &[0.0, nan, 1.0, 2.0, nan]),
                Some(sig("r", "m", &[nan, nan, nan, nan, nan])),
                Some(sig("u", "", &[nan, nan, nan, nan, nan])),
                true,
            ),
        ),
        (
            "constant",
            time_panels(
                "constant",
                &[0.0, 1.0, 2.0],
                &[sig("c", "Pa", &c), sig("z", "", &z)],
            ),
        ),
        (
            "huge",
            time_panels(
                "huge",
                &[0.0, 1.0, 2.0],
                &[sig("e", "J", &[-1e300, 1e300, 1e307])],
            ),
        ),
        (
            "tiny",
            time_panels(
                "tiny",
                &[0.0, 1e-12, 2e-12],
                &[sig("y", "", &[1e-300, 3e-300, 2e-300])],
            ),
        ),
        (
            "mismatched",
            time_panels(
                "mismatched",
                &[0.0, 1.0, 2.0, 3.0],
                &[sig("y", "kg m^-5", &[1.0, 2.0])],
            ),
        ),
        (
            "bode-nonpositive",
            bode(
                "b",
                &[-1.0, 0.0, 5.0],
                &[1.0, 2.0, 3.0],
                &[0.0, nan, -90.0],
                &[(0.0, "x")],
            ),
        ),
        ("bode-empty", bode("b", &[], &[], &[], &[(10.0, "m")])),
    ];
    for (name, fig) in cases {
        let png = render_png(&fig).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(png_size(&png), (1600, fig.height), "{name}");
        let svg = render_svg(&fig).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(svg.contains("</svg>"), "{name}");
    }
    // Overflowing ranges and impossible figures: clean errors.
    let mut p = Panel::new("x", "y");
    p.series.push(Series::new(
        "s",
        vec![0.0, 1.0],
        vec![-f64::MAX, f64::MAX],
        LineStyle::solid(0),
    ));
    let fig = Figure {
        panels: vec![p],
        ..Figure::new("overflow")
    };
    assert!(matches!(render_png(&fig), Err(PlotError::BadRange { .. })));
    assert!(matches!(
        render_svg(&Figure::new("none")),
        Err(PlotError::NoPanels)
    ));
    let mut tiny = fig_ok();
    tiny.width = 10;
    assert!(matches!(render_png(&tiny), Err(PlotError::BadSize { .. })));
    let err = write_png(&fig_ok(), Path::new("/nonexistent-dir/x.png")).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }), "{err}");
}

fn fig_ok() -> Figure {
    let s = Signal {
        name: "x",
        unit: "m",
        values: &[0.0, 1.0],
    };
    time_panels("t", &[0.0, 1.0], &[s])
}

#[test]
fn y_range_clips_and_inverted_range_is_accepted() {
    let mut p = Panel::new("x (-)", "y (-)");
    p.y_range = Some((1.0, -1.0));
    p.series.push(Series::new(
        "a",
        linspace(0.0, 1.0, 50),
        linspace(-5.0, 5.0, 50),
        LineStyle::solid(0),
    ));
    let plan = plan_figure(&Figure {
        panels: vec![p],
        ..Figure::new("")
    })
    .unwrap();
    let pp = &plan.panels[0];
    assert_eq!((pp.y.lo, pp.y.hi), (-1.0, 1.0));
    for line in &pp.series[0].lines {
        for &(_, y) in line {
            assert!((-1.0..=1.0).contains(&y));
        }
    }
}

#[test]
fn auto_scale_picks_si_prefixes() {
    assert_eq!(auto_scale("m", &[0.0, 0.05]), (1e3, "mm".to_string()));
    assert_eq!(auto_scale("m", &[0.3]), (1.0, "m".to_string()));
    assert_eq!(auto_scale("m", &[2.5]), (1.0, "m".to_string()));
    assert_eq!(auto_scale("Pa", &[1e7, 3.5e7]), (1e-6, "MPa".to_string()));
    assert_eq!(auto_scale("Pa", &[2e5]), (1e-3, "kPa".to_string()));
    assert_eq!(auto_scale("Pa", &[1e8]), (1e-6, "MPa".to_string()));
    assert_eq!(auto_scale("s", &[0.0, 0.05]), (1e3, "ms".to_string()));
    assert_eq!(auto_scale("s", &[0.0, 5e4]), (1.0, "s".to_string()));
    assert_eq!(auto_scale("m/s", &[0.02]), (1e3, "mm/s".to_string()));
    assert_eq!(auto_scale("m", &[2e-5]), (1e6, "µm".to_string()));
    assert_eq!(auto_scale("m^3/s", &[1e-4]), (6e4, "L/min".to_string()));
    assert_eq!(auto_scale("-", &[1e-7]), (1.0, "-".to_string()));
    assert_eq!(auto_scale("dB", &[1e5]), (1.0, "dB".to_string()));
    assert_eq!(auto_scale("kg/s", &[3e-4]), (1e4, "10⁻⁴ kg/s".to_string()));
    assert_eq!(auto_scale("Pa", &[f64::NAN]), (1.0, "Pa".to_string()));
    assert_eq!(auto_scale("Pa", &[]), (1.0, "Pa".to_string()));
}

#[test]
fn tick_labels_are_clean() {
    let t = linear_ticks(0.0, 0.9, 5, false);
    let labels: Vec<&str> = t.major.iter().map(|m| m.1.as_str()).collect();
    assert_eq!(labels, ["0", "0.2", "0.4", "0.6", "0.8"]);
    let t = linear_ticks(-0.35, 0.35, 6, false);
    let labels: Vec<&str> = t.major.iter().map(|m| m.1.as_str()).collect();
    assert_eq!(labels, ["−0.3", "−0.2", "−0.1", "0", "0.1", "0.2", "0.3"]);
    let t = linear_ticks(0.0, 3e7, 6, false);
    assert_eq!(t.major[1].1, "0.5×10⁷");
    let t = linear_ticks(-200.0, 0.0, 5, true);
    let labels: Vec<&str> = t.major.iter().map(|m| m.1.as_str()).collect();
    assert_eq!(labels, ["−180", "−135", "−90", "−45", "0"]);
    let t = log_ticks(-1.0, 3.0, 10);
    let labels: Vec<&str> = t.major.iter().map(|m| m.1.as_str()).collect();
    assert_eq!(labels, ["0.1", "1", "10", "100", "1000"]);
    assert_eq!(t.minor.len(), 4 * 8);
    let t = log_ticks(1.0, 1.5, 10);
    let labels: Vec<&str> = t.major.iter().map(|m| m.1.as_str()).collect();
    assert_eq!(labels, ["10", "20", "30"]);
}

/// A mass-spring-damper driven by a force step (its input `F` for a frequency response).
static MSD_FILES: &[(&str, &str)] = &[(
    "msd.toml",
    r#"
[model]
name = "msd"
[parameters]
m = "1 kg"
k = "100 N/m"
b = "5 N*s/m"
[elements]
F = { type = "Se", effort = "1 N" }
J = { type = "1" }
M = { type = "I", I = "m", domain = "translation" }
K = { type = "C", C = "1/k" }
D = { type = "R", R = "b" }
[bonds]
b0 = "F -> J"
b1 = "J -> M"
b2 = "J -> K"
b3 = "J -> D"
[outputs]
x = "K.q"
v = "M.f"
[simulation]
t_end = 1.0
dt_out = 0.01
"#,
)];

fn run_msd(experiment: &str) -> powerbond::experiment::ExperimentResult {
    let ex = powerbond::experiment::read_experiment_str("exp.toml", experiment)
        .expect("a valid experiment");
    let src = powerbond::experiment::EmbeddedSource { files: MSD_FILES };
    powerbond::experiment::run(&ex, &src, &[]).expect("the run")
}

#[test]
fn experiment_figures_follow_the_plot_section() {
    let res = run_msd(
        "[experiment]\nname = \"step\"\nmodel = \"msd.toml\"\n[plot]\nkind = \"signals\"\npanels = [[\"x\"], [\"v\"]]\n",
    );
    let figs = crate::experiment_figures(&res).expect("the figures");
    assert_eq!(figs.len(), 1);
    assert_eq!(figs[0].0, "step");
    let labels: Vec<&str> = figs[0]
        .1
        .panels
        .iter()
        .map(|p| p.y_label.as_str())
        .collect();
    assert_eq!(labels.len(), 2, "{labels:?}");
    assert!(
        labels[0].contains("(m") || labels[0].contains("mm)"),
        "{labels:?}"
    );
    // a panel naming a column the run does not have: an error naming the file
    let res = run_msd(
        "[experiment]\nname = \"step\"\nmodel = \"msd.toml\"\n[plot]\nkind = \"signals\"\npanels = [[\"p_A\"]]\n",
    );
    let e = crate::experiment_figures(&res).unwrap_err();
    assert!(e.starts_with("exp.toml: "), "{e}");
    assert!(e.contains("p_A"), "{e}");
}

#[test]
fn a_frequency_experiment_gives_its_bode_diagram_with_markers() {
    let res = run_msd(
        "[experiment]\nname = \"fr\"\ndescription = \"force to position\"\nmodel = \"msd.toml\"\nkind = \"frequency\"\n\
         [frequency]\ninput = \"F\"\noutput = \"x\"\nf_min = 0.1\nf_max = 10.0\npoints = 50\n\
         [plot]\nkind = \"bode\"\nmarkers = { \"f_n\" = 1.5915 }\n",
    );
    let fr = res.freq.as_ref().expect("a frequency response");
    let figs = crate::experiment_figures(&res).expect("the figures");
    assert_eq!(figs.len(), 1);
    let (stem, fig) = &figs[0];
    assert_eq!(stem, "fr");
    assert_eq!(fig.title, "fr: force to position");
    assert_eq!(fig.panels.len(), 2, "magnitude and phase");
    assert_eq!(fig.panels[0].series[0].x, fr.frequency_hz);
    assert_eq!(fig.panels[0].series[0].y, fr.magnitude_db);
    assert!(fig.panels[0]
        .markers
        .iter()
        .any(|m| m.label == "f_n" && (m.x - 1.5915).abs() < 1e-12));
}

#[test]
fn csv_figure_takes_columns_and_units_from_the_header() {
    let table = powerbond::sim::read_csv(
        "time [s],x [m],p_A [Pa],p_B [Pa]\n0,0.001,1e5,2e5\n0.1,0.002,1.5e5,2.5e5\n",
    )
    .expect("a result CSV");
    // every column: one panel per unit, pressures together
    let f = crate::csv_figure("r.csv", &table, &[], "r.csv").expect("a figure");
    assert_eq!(f.title, "r.csv");
    assert_eq!(f.panels.len(), 2);
    let legends: Vec<Vec<&str>> = f
        .panels
        .iter()
        .map(|p| p.series.iter().map(|s| s.label.as_str()).collect())
        .collect();
    assert_eq!(legends, [vec!["x"], vec!["p_A", "p_B"]]);
    // the named columns only, blanks ignored
    let f = crate::csv_figure("t", &table, &[" p_B".into()], "r.csv").expect("a figure");
    assert_eq!(f.panels.len(), 1);
    assert_eq!(f.panels[0].series[0].label, "p_B");
    assert_eq!(f.panels[0].series[0].x, [0.0, 0.1]);
    let e = crate::csv_figure("t", &table, &["q".into()], "r.csv").unwrap_err();
    assert_eq!(
        e,
        "r.csv: no column 'q' to plot; the columns are: x, p_A, p_B"
    );
    // time is the x axis, not a column to plot
    assert!(crate::csv_figure("t", &table, &["time".into()], "r.csv").is_err());
    let only_time = powerbond::sim::read_csv("time [s]\n0\n1\n").expect("a CSV");
    let e = crate::csv_figure("t", &only_time, &[], "t.csv").unwrap_err();
    assert_eq!(e, "t.csv: the table has no columns besides time");
}
