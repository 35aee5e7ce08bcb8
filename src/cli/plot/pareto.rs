//! `flowguide plot pareto` (seed Fig. 7): from a sweep's rows, energy against state error in
//! the `--metric` convention (a log energy axis for `squared`, linear for `authors`), one
//! panel per combination of the other swept values; per horizon its front and knee (break
//! point), colour = T_H; the asked runs ringed.

use std::path::PathBuf;

use clap::Args;

use super::runs::{bad, near};
use crate::cli::analyze::read_sweep_rows;
use crate::cli::CliError;
use flowguide_core::analysis::pareto::{front, knee, KneeAxes};
use flowguide_core::analysis::row::Row;
use flowguide_core::analysis::study::{points_of, Convention, HORIZON, R_OVER_Q};
use flowguide_plot::figures::{pareto_png, Front, ParetoFigure, ParetoPanel};

#[derive(Debug, Clone, Args)]
pub struct ParetoArgs {
    /// Sweep rows (JSON lines).
    pub sweep: PathBuf,
    /// Only these horizons (default: every horizon of the sweep).
    #[arg(long, value_delimiter = ',')]
    pub horizons: Vec<f64>,
    /// Runs to ring, as T_H:R/Q (the row of that horizon with the nearest R/Q), e.g.
    /// `2:1.905,2:14.45,2:75.86` (the seed's Fig. 7).
    #[arg(long, value_delimiter = ',', value_parser = parse_pair)]
    pub highlight: Vec<(f64, f64)>,
    /// The sums on the axes: `squared` (log energy) or `authors` (linear, as the seed's Fig. 7).
    #[arg(long, default_value = "squared")]
    pub metric: Convention,
    /// Output image.
    #[arg(long)]
    pub out: PathBuf,
}

/// `A:B` as two finite numbers.
fn parse_pair(s: &str) -> Result<(f64, f64), String> {
    let (x, y) = s
        .split_once(':')
        .ok_or_else(|| format!("expected T_H:R/Q, got `{s}`"))?;
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|f| f.is_finite())
            .ok_or_else(|| format!("`{v}` is not a finite number"))
    };
    Ok((num(x)?, num(y)?))
}

/// A row's swept values other than T_H and R/Q, as a panel caption (`flow.omega` as the
/// gyre period).
fn panel_caption(r: &Row) -> String {
    let parts: Vec<String> = r
        .params
        .iter()
        .filter(|(k, _)| k.as_str() != HORIZON && k.as_str() != R_OVER_Q)
        .map(|(k, v)| match (k.as_str(), v.as_f64()) {
            ("flow.omega", Some(w)) => format!("gyre period {:.1}", 2.0 * std::f64::consts::PI / w),
            _ => format!("{k} = {v}"),
        })
        .collect();
    parts.join(", ")
}

/// The figure's PNG bytes.
pub fn figure(a: &ParetoArgs) -> Result<Vec<u8>, CliError> {
    let rows = read_sweep_rows(&a.sweep)?;
    let keep_h = |h: Option<f64>| {
        a.horizons.is_empty() || h.is_some_and(|h| a.horizons.iter().any(|&k| near(h, k)))
    };
    let ok: Vec<&Row> = rows
        .iter()
        .filter(|r| r.summary.is_some() && keep_h(r.param(HORIZON)))
        .collect();
    if ok.is_empty() {
        return Err(bad(format!(
            "{}: no successful rows (at the asked horizons)",
            a.sweep.display()
        )));
    }
    let c = a.metric;
    let log_y = c.knee_axes() == KneeAxes::LogEnergy;
    let y_of = |e: f64| if log_y { e.max(1e-12).log10() } else { e };
    // One panel per combination of the other swept values (one panel if there are none).
    let mut groups: Vec<(String, Vec<&Row>)> = Vec::new();
    for r in &ok {
        let cap = panel_caption(r);
        match groups.iter_mut().find(|(k, _)| *k == cap) {
            Some((_, v)) => v.push(r),
            None => groups.push((cap, vec![r])),
        }
    }
    let mut horizons: Vec<f64> = ok.iter().filter_map(|r| r.param(HORIZON)).collect();
    horizons.sort_by(f64::total_cmp);
    horizons.dedup_by(|x, y| near(*x, *y));
    let (hmin, hmax) = (
        horizons.first().copied().unwrap_or(0.0),
        horizons.last().copied().unwrap_or(1.0),
    );
    let panels = groups
        .iter()
        .map(|(cap, members)| {
            let points = members
                .iter()
                .map(|r| {
                    let k = c.costs(r.summary.as_ref().expect("filtered"));
                    (
                        k.state_error,
                        y_of(k.energy),
                        r.param(HORIZON).unwrap_or(hmin),
                    )
                })
                .collect();
            let fronts = horizons
                .iter()
                .map(|&h| {
                    let group: Vec<&Row> = members
                        .iter()
                        .copied()
                        .filter(|r| r.param(HORIZON).is_some_and(|v| near(v, h)))
                        .collect();
                    let f = front(&points_of(&group, c));
                    Front {
                        horizon: h,
                        line: f.iter().map(|p| (p.state_error, y_of(p.energy))).collect(),
                        knee: knee(&f, c.knee_axes())
                            .map(|(k, _)| (f[k].state_error, y_of(f[k].energy))),
                    }
                })
                .collect();
            // The asked runs, ringed: the row of that horizon with the nearest R/Q.
            let rings = a
                .highlight
                .iter()
                .filter_map(|&(h, q)| {
                    let r = members
                        .iter()
                        .filter(|r| r.param(HORIZON).is_some_and(|v| near(v, h)))
                        .min_by(|x, y| {
                            let d = |r: &Row| (r.param(R_OVER_Q).unwrap_or(f64::NAN) - q).abs();
                            d(x).total_cmp(&d(y))
                        })?;
                    let k = c.costs(r.summary.as_ref().expect("filtered"));
                    Some((k.state_error, y_of(k.energy), h))
                })
                .collect();
            ParetoPanel {
                caption: if cap.is_empty() {
                    "energy against state error (colour: T_H)".to_string()
                } else {
                    format!("{cap}: energy against state error")
                },
                points,
                fronts,
                rings,
            }
        })
        .collect();
    let (x_desc, y_desc) = c.axis_labels();
    Ok(pareto_png(&ParetoFigure {
        panels,
        log_y,
        x_desc: x_desc.into(),
        y_desc: y_desc.into(),
        horizons: (hmin, hmax),
    })?)
}
