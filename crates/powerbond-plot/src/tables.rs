//! The figure of an experiment's result table (a band experiment's error against
//! frequency, a drive iteration's convergence): one panel per group of columns against
//! the table's x column.

use crate::{auto_scale, Figure, LineStyle, Panel, Series};
use powerbond::experiment::ResultTable;

/// `name (unit)` with the unit left out when it is `1`.
fn label(name: &str, unit: &str) -> String {
    if unit == "1" || unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} ({unit})")
    }
}

/// One panel per entry of `tab.panels`, each column a line against column `tab.x`
/// (logarithmic x axis when `tab.log_x`); the y unit is rescaled with [`auto_scale`]
/// from the panel's first column. Rows with a non-finite value break the line.
pub fn table_figure(tab: &ResultTable) -> Figure {
    let x: Vec<f64> = tab.rows.iter().map(|r| r[tab.x]).collect();
    let x_label = label(&tab.names[tab.x], &tab.units[tab.x]);
    let mut panels = Vec::new();
    for cols in &tab.panels {
        let Some(&first) = cols.first() else { continue };
        let all: Vec<f64> = cols
            .iter()
            .flat_map(|&c| tab.rows.iter().map(move |r| r[c]))
            .collect();
        let (factor, unit) = auto_scale(&tab.units[first], &all);
        let y_label = if cols.len() == 1 {
            label(&tab.names[first], &unit)
        } else {
            label(tab.names[first].split(' ').next().unwrap_or(""), &unit)
        };
        let mut p = Panel::new(x_label.clone(), y_label);
        p.log_x = tab.log_x;
        for (i, &c) in cols.iter().enumerate() {
            let y: Vec<f64> = tab.rows.iter().map(|r| r[c] * factor).collect();
            p.series.push(Series::new(
                tab.names[c].clone(),
                x.clone(),
                y,
                LineStyle::nth(i),
            ));
        }
        panels.push(p);
    }
    Figure {
        panels,
        ..Figure::new(tab.title.clone())
    }
}
