//! The figures of a sweep table (`powerbond sweep`, `powerbond merge --plot`): a metric
//! against one varied parameter, the labels and units from the table's `# units:` and
//! `# metric_units:` lines ([`powerbond::sweep::table::Table`]), one group (a line) per
//! value of the other grid parameters, Monte Carlo samples as dots.

use crate::{sweep, Figure, SweepGroup};
use powerbond::sweep::table::{fmt_value, resolve_plot, Table};
use std::collections::BTreeMap;

/// The (metric column, parameter) pairs to plot for the requests `req` (each
/// `METRIC:PARAM`, resolved by [`resolve_plot`] against the table's `metrics`, the varied
/// `params` and the model's parameter names `model_names`); without requests, each metric
/// against the first varied parameter. An error names the request that does not resolve.
pub fn sweep_plot_pairs(
    req: &[String],
    metrics: &[String],
    params: &[String],
    model_names: &[String],
) -> Result<Vec<(String, String)>, String> {
    if req.is_empty() {
        return Ok(match params.first() {
            Some(p) => metrics.iter().map(|m| (m.clone(), p.clone())).collect(),
            None => Vec::new(),
        });
    }
    req.iter()
        .map(|r| resolve_plot(r, metrics, params, model_names))
        .collect()
}

/// A file-name-safe form of a column name: characters other than ASCII letters, digits
/// and `_` become `_`, and `_` at either end is dropped (`max(x)` → `max_x`).
fn stem(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect::<String>()
        .trim_matches('_')
        .to_string()
}

/// The file stem of the figure of `metric` against `param`: `sweep-METRIC-vs-PARAM`, each
/// name made file-name safe (`sweep-max_x-vs-b` for `max(x)` against `b`).
pub fn sweep_figure_stem(metric: &str, param: &str) -> String {
    format!("sweep-{}-vs-{}", stem(metric), stem(param))
}

/// The figure of the metric column `metric` against the varied parameter `param` of the
/// table `t`. The x axis is `param (unit)` from `# units:` (`(-)` when the table gives
/// none), the y axis `metric (unit)` from `# metric_units:`; the title names the
/// experiment. The parameters varied by Monte Carlo (`# vary: NAME~...`) make the figure a
/// scatter plot; each combination of the other grid parameters is one group, labelled
/// `NAME = VALUE UNIT, ...`, in the order of first appearance.
pub fn sweep_table_figure(t: &Table, metric: &str, param: &str) -> Figure {
    let params = t.params();
    let x = t.column(param);
    let y = t.column(metric);
    // Monte Carlo parameters are drawn as dots; the other grid parameters make the groups.
    let mc: Vec<String> = t
        .header_value("vary")
        .iter()
        .filter_map(|v| {
            let i = v.find(['=', '~'])?;
            (v.as_bytes()[i] == b'~').then(|| v[..i].to_string())
        })
        .collect();
    let scatter = !mc.is_empty();
    let others: Vec<usize> = params
        .iter()
        .enumerate()
        .filter(|(_, p)| *p != param && !mc.contains(p))
        .map(|(k, _)| k)
        .collect();
    let other_cols: Vec<Vec<f64>> = others.iter().map(|&k| t.column(&params[k])).collect();
    let mut groups: BTreeMap<String, (usize, Vec<f64>, Vec<f64>)> = BTreeMap::new();
    for i in 0..x.len().min(y.len()) {
        let label: Vec<String> = others
            .iter()
            .zip(&other_cols)
            .map(|(&k, c)| {
                let u = t.unit(&params[k]);
                let u = if u == "-" {
                    String::new()
                } else {
                    format!(" {u}")
                };
                format!("{} = {}{u}", params[k], fmt_value(c[i]))
            })
            .collect();
        let n = groups.len();
        let g = groups
            .entry(label.join(", "))
            .or_insert((n, Vec::new(), Vec::new()));
        g.1.push(x[i]);
        g.2.push(y[i]);
    }
    let mut groups: Vec<(usize, SweepGroup)> = groups
        .into_iter()
        .map(|(l, (n, xs, ys))| (n, (l, xs, ys)))
        .collect();
    groups.sort_by_key(|g| g.0);
    let unit = t.unit(param);
    let x_label = if unit == "-" {
        format!("{param} (-)")
    } else {
        format!("{param} ({unit})")
    };
    let mu = t.metric_unit(metric);
    let y_label = if mu.is_empty() {
        metric.to_string()
    } else {
        format!("{metric} ({mu})")
    };
    let exp = t
        .header_value("experiment")
        .first()
        .and_then(|e| e.split(' ').next().map(str::to_string))
        .unwrap_or_default();
    sweep(
        &format!("{exp}: {metric} against {param}"),
        &x_label,
        &y_label,
        groups.into_iter().map(|g| g.1).collect(),
        scatter,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// A 2 x 2 grid (b in kg/s, k in N/m) and one metric in m.
    const GRID: &str = "# sweep_id: 0123456789abcdef\n# experiment: msd (exp.toml)\n\
        # runs: 4\n# vary: b=1,3\n# vary: k=100,200\n# units: b=kg/s; k=N/m\n\
        # metric_units: max(x)=m\n\
        run,b,k,status,max(x),max(x)_pass,all_pass,message\n\
        0,1,100,ok,0.05,PASS,PASS,\n1,1,200,ok,0.025,PASS,PASS,\n\
        2,3,100,ok,0.04,PASS,PASS,\n3,3,200,ok,0.02,PASS,PASS,\n";

    fn grid() -> Table {
        Table::parse(GRID, Path::new("grid.csv")).expect("a valid table")
    }

    #[test]
    fn pairs_default_to_each_metric_against_the_first_parameter() {
        let t = grid();
        let (m, p) = (t.metrics(), t.params());
        assert_eq!(
            sweep_plot_pairs(&[], &m, &p, &[]),
            Ok(vec![("max(x)".to_string(), "b".to_string())])
        );
        // the signal may be left out of the metric's name
        assert_eq!(
            sweep_plot_pairs(&["max:k".into()], &m, &p, &[]),
            Ok(vec![("max(x)".to_string(), "k".to_string())])
        );
        let e = sweep_plot_pairs(&["mean:k".into()], &m, &p, &[]).unwrap_err();
        assert!(e.contains("mean:k"), "{e}");
        assert_eq!(sweep_plot_pairs(&[], &m, &[], &[]), Ok(vec![]));
    }

    #[test]
    fn stems_are_file_name_safe() {
        assert_eq!(sweep_figure_stem("max(x)", "b"), "sweep-max_x-vs-b");
        assert_eq!(
            sweep_figure_stem("overshoot_percent(valve.x)", "ctl.K_p"),
            "sweep-overshoot_percent_valve_x-vs-ctl_K_p"
        );
    }

    #[test]
    fn groups_labels_and_units_come_from_the_table() {
        let f = sweep_table_figure(&grid(), "max(x)", "b");
        assert_eq!(f.title, "msd: max(x) against b");
        assert_eq!(f.panels.len(), 1);
        let p = &f.panels[0];
        assert_eq!(p.x_label, "b (kg/s)");
        // 0.02 .. 0.05 m is drawn in mm
        assert_eq!(p.y_label, "max(x) (mm)");
        let close = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(a, b)| (a - b).abs() < 1e-9)
        };
        // one line per value of k, in the order of the table, through its two runs
        let labels: Vec<&str> = p.series.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(labels, ["k = 100 N/m", "k = 200 N/m"]);
        assert_eq!(p.series[0].x, [1.0, 3.0]);
        assert!(close(&p.series[0].y, &[50.0, 40.0]), "{:?}", p.series[0].y);
        assert!(close(&p.series[1].y, &[25.0, 20.0]), "{:?}", p.series[1].y);
        // against k, the groups are the values of b
        let f = sweep_table_figure(&grid(), "max(x)", "k");
        let labels: Vec<&str> = f.panels[0]
            .series
            .iter()
            .map(|s| s.label.as_str())
            .collect();
        assert_eq!(labels, ["b = 1 kg/s", "b = 3 kg/s"]);
    }

    #[test]
    fn monte_carlo_parameters_make_a_scatter_without_groups() {
        let text = GRID
            .replace("# vary: k=100,200", "# vary: k~uniform(100,200)")
            .replace("# runs: 4\n", "# runs: 4\n# samples: 2 seed: 0\n");
        let t = Table::parse(&text, Path::new("mc.csv")).expect("a valid table");
        let f = sweep_table_figure(&t, "max(x)", "b");
        let p = &f.panels[0];
        assert_eq!(p.series.len(), 1, "k is drawn, not grouped");
        assert_eq!(p.series[0].label, "");
        // each point a dot: a NaN after each breaks the line
        assert_eq!(p.series[0].x.len(), 8);
        assert_eq!(p.series[0].x.iter().filter(|v| v.is_finite()).count(), 4);
        // a parameter without a unit in the table is labelled (-)
        let t = Table::parse(
            &GRID.replace("# units: b=kg/s; k=N/m\n", ""),
            Path::new("nounits.csv"),
        )
        .expect("a valid table");
        let f = sweep_table_figure(&t, "max(x)", "b");
        assert_eq!(f.panels[0].x_label, "b (-)");
        let labels: Vec<&str> = f.panels[0]
            .series
            .iter()
            .map(|s| s.label.as_str())
            .collect();
        assert_eq!(labels, ["k = 100", "k = 200"]);
    }
}
