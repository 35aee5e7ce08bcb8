//! The cost series of the R/Q and horizon figures: `J`, `Q x J_e`, `R x J_u` in the
//! `--metric` convention against a swept value, from sweep rows or from the figure's own
//! runs; and whether an axis is better drawn logarithmic.

use super::runs::{model, near};
use flowguide_config::Config;
use flowguide_core::analysis::row::{ParamValue, Row};
use flowguide_core::analysis::study::Convention;
use flowguide_core::flow::FlowField;
use flowguide_core::sim::Run;
use flowguide_plot::panels::{Line, Rgb};

/// The colours of `J`, `Q x J_e`, `R x J_u`.
pub const J_COLOURS: [Rgb; 3] = [(20, 20, 20), (31, 119, 180), (214, 39, 40)];

/// `J`, `J_e`, `J_u` in `c` against `x(row)` for rows passing `keep`, sorted by x.
pub fn cost_series(rows: &[Row], x: &str, c: Convention, keep: impl Fn(&Row) -> bool) -> Vec<Line> {
    let mut pts: Vec<(f64, [f64; 3])> = rows
        .iter()
        .filter(|r| keep(r))
        .filter_map(|r| {
            let k = c.costs(r.summary.as_ref()?);
            Some((r.param(x)?, [k.j_total, k.j_state, k.j_control]))
        })
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (state, energy) = c.axis_labels();
    [
        "total cost".to_string(),
        format!("Q x {state}"),
        format!("R x {energy}"),
    ]
    .iter()
    .enumerate()
    .map(|(k, name)| Line {
        label: name.to_string(),
        rgb: J_COLOURS[k],
        points: pts.iter().map(|p| (p.0, p.1[k])).collect(),
    })
    .collect()
}

/// Whether values (of one axis) are better drawn on a log axis: all positive and not evenly
/// spaced (the seed's Fig. 2 grid R/Q = 0, 1, ..., 99 is linear, its Fig. 7 grid logarithmic).
pub fn log_axis(values: &[f64]) -> bool {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|x, y| near(*x, *y));
    if v.iter().any(|&x| x <= 0.0) {
        return false;
    }
    if v.len() < 3 {
        return true;
    }
    let d: Vec<f64> = v.windows(2).map(|w| w[1] - w[0]).collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    d.iter().any(|x| (x - mean).abs() > 1e-6 * mean)
}

/// Rows of a sweep at the config's frequency (if the sweep varies it).
pub fn same_flow(r: &Row, cfg: &Config) -> bool {
    r.param("flow.omega")
        .is_none_or(|w| model(cfg).forcing_omega().is_some_and(|o| near(w, o)))
}

/// The cost series of the figure's own runs against `x(config)`.
pub fn runs_series_of(
    cfgs: &[Config],
    runs: &[Run],
    c: Convention,
    x: impl Fn(&Config) -> f64,
) -> Vec<Line> {
    let rows: Vec<Row> = cfgs
        .iter()
        .zip(runs)
        .enumerate()
        .map(|(i, (c, r))| Row {
            index: i,
            params: [("x".to_string(), ParamValue::Float(x(c)))].into(),
            summary: Some(r.summary.clone()),
            features: None,
            error: None,
        })
        .collect();
    cost_series(&rows, "x", c, |_| true)
}
