//! The panels the seed's figures are made of, each drawn into a part of a figure: a chart of
//! the model domain, a trajectory over its flow, a line chart (optionally on a log x axis),
//! two overlaid histograms.
//!
//! Coordinates are model units (x east, y north); trajectories are coloured by the
//! instantaneous energy `|u|^2 = u_x^2 + u_y^2` over `emax` (viridis). Colours are RGB
//! triples, so callers need no plotters types.

use plotters::prelude::*;

use flowguide_core::analysis::histogram::Pair;
use flowguide_core::flow::{Domain, FlowField, Vec2};
use flowguide_core::sim::StepRecord;

use crate::draw::{draw_err, energy_path, quiver, Area, ModelChart};
use crate::PlotError;

/// A colour as red, green, blue.
pub type Rgb = (u8, u8, u8);

pub(crate) fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// The instantaneous energy `|u|^2` of a step.
pub fn energy(r: &StepRecord) -> f64 {
    r.ux * r.ux + r.uy * r.uy
}

/// The largest `|u|^2` of the records (at least `1e-12`, so it can divide).
pub fn max_energy<'a>(records: impl IntoIterator<Item = &'a [StepRecord]>) -> f64 {
    records
        .into_iter()
        .flat_map(|r| r.iter().map(energy))
        .fold(0.0f64, f64::max)
        .max(1e-12)
}

/// A chart over `xr x yr` (model units) with axes and `caption`, in a figure's panel.
pub(crate) fn domain_chart<'a, DB: DrawingBackend>(
    area: &'a Area<DB>,
    caption: &str,
    xr: (f64, f64),
    yr: (f64, f64),
) -> Result<ModelChart<'a, 'a, DB>, PlotError> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 15))
        .margin(6)
        .x_label_area_size(25)
        .y_label_area_size(35)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style(("sans-serif", 11))
        .x_labels(5)
        .y_labels(3)
        .draw()
        .map_err(draw_err)?;
    Ok(chart)
}

/// [`domain_chart`] over the whole domain `d`.
pub(crate) fn whole_domain<'a, DB: DrawingBackend>(
    area: &'a Area<DB>,
    caption: &str,
    d: Domain,
) -> Result<ModelChart<'a, 'a, DB>, PlotError> {
    domain_chart(area, caption, (d.x_min, d.x_max), (d.y_min, d.y_max))
}

/// The goal as a red cross of `size` pixels.
pub(crate) fn goal_cross<DB: DrawingBackend>(
    chart: &mut ModelChart<'_, '_, DB>,
    g: Vec2,
    size: u32,
) -> Result<(), PlotError> {
    chart
        .draw_series([Cross::new((g[0], g[1]), size, RED.stroke_width(2))])
        .map_err(draw_err)?;
    Ok(())
}

/// A planned path (model points) dashed in black.
pub(crate) fn dashed_plan<DB: DrawingBackend>(
    chart: &mut ModelChart<'_, '_, DB>,
    p: &[Vec2],
) -> Result<(), PlotError> {
    chart
        .draw_series(DashedLineSeries::new(
            p.iter().map(|q| (q[0], q[1])).collect::<Vec<_>>(),
            6,
            4,
            BLACK.stroke_width(2),
        ))
        .map_err(draw_err)?;
    Ok(())
}

/// A run in a trajectory panel: its records over `flow` (quiver at `t_flow`), from `start`
/// to `goal`.
#[derive(Debug, Clone)]
pub struct TrajectoryPanel<'a, F> {
    pub caption: String,
    pub flow: &'a F,
    /// Model time of the quiver (the run's end).
    pub t_flow: f64,
    pub records: &'a [StepRecord],
    pub start: Vec2,
    pub goal: Vec2,
}

/// A trajectory panel: quiver at `t_flow`, path coloured by `|u|^2 / emax`, start (circle)
/// and goal (cross).
pub(crate) fn trajectory_panel<DB: DrawingBackend, F: FlowField + Clone>(
    area: &Area<DB>,
    p: &TrajectoryPanel<'_, F>,
    emax: f64,
) -> Result<(), PlotError> {
    let mut chart = whole_domain(area, &p.caption, p.flow.domain())?;
    quiver(&mut chart, p.flow, p.t_flow, 24)?;
    energy_path(&mut chart, p.records, emax, 2)?;
    let s = p.start;
    chart
        .draw_series([Circle::new((s[0], s[1]), 4, BLACK.filled())])
        .map_err(draw_err)?;
    goal_cross(&mut chart, p.goal, 6)
}

/// A line series: its legend label, colour and points.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    pub label: String,
    pub rgb: Rgb,
    pub points: Vec<(f64, f64)>,
}

/// A line chart: series, vertical dashed marks at x values, points or lines.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    pub caption: String,
    pub x_desc: String,
    pub y_desc: String,
    /// The x values plotted as `log10` and labelled as values.
    pub log_x: bool,
    pub series: Vec<Line>,
    /// x values marked by dashed vertical lines.
    pub marks: Vec<f64>,
    /// Points (circles) rather than lines.
    pub points_only: bool,
}

impl LineChart {
    fn tx(&self, x: f64) -> f64 {
        if self.log_x {
            x.max(1e-300).log10()
        } else {
            x
        }
    }

    /// The plotted points that are finite (a chart without any cannot be drawn).
    fn finite_points(&self) -> Vec<(f64, f64)> {
        self.series
            .iter()
            .flat_map(|s| s.points.iter().map(|&(x, y)| (self.tx(x), y)))
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect()
    }

    /// Whether the chart has a finite point to draw.
    pub fn is_drawable(&self) -> bool {
        !self.finite_points().is_empty()
    }
}

/// Draws `lc` into `area`, its axes fitted to the finite points.
pub(crate) fn line_panel<DB: DrawingBackend>(
    area: &Area<DB>,
    lc: &LineChart,
) -> Result<(), PlotError> {
    let pts = lc.finite_points();
    if pts.is_empty() {
        return Err(PlotError("nothing to plot: no finite points".into()));
    }
    let log_x = lc.log_x;
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in &pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let padx = ((x1 - x0) * 0.03).max(1e-6);
    let pady = ((y1 - y0) * 0.05).max(1e-6);
    let mut chart = ChartBuilder::on(area)
        .caption(&lc.caption, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d((x0 - padx)..(x1 + padx), (y0 - pady).min(0.0)..(y1 + pady))
        .map_err(draw_err)?;
    let fmt = move |v: &f64| {
        if log_x {
            let x = 10f64.powf(*v);
            if x >= 1.0 {
                format!("{x:.0}")
            } else {
                format!("{x:.2}")
            }
        } else {
            format!("{v:.1}")
        }
    };
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .label_style(("sans-serif", 12))
        .x_desc(lc.x_desc.as_str())
        .y_desc(lc.y_desc.as_str())
        .x_label_formatter(&fmt)
        .draw()
        .map_err(draw_err)?;
    for &m in &lc.marks {
        let x = lc.tx(m);
        chart
            .draw_series(DashedLineSeries::new(
                [(x, (y0 - pady).min(0.0)), (x, y1 + pady)],
                4,
                4,
                RGBColor(150, 150, 150).stroke_width(1),
            ))
            .map_err(draw_err)?;
    }
    for s in &lc.series {
        let c = rgb(s.rgb);
        let p: Vec<(f64, f64)> = s.points.iter().map(|&(x, y)| (lc.tx(x), y)).collect();
        if lc.points_only {
            chart
                .draw_series(p.iter().map(|&q| Circle::new(q, 3, c.filled())))
                .map_err(draw_err)?
                .label(s.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 8, y), 3, c.filled()));
        } else {
            chart
                .draw_series(LineSeries::new(p.clone(), c.stroke_width(2)))
                .map_err(draw_err)?
                .label(s.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

/// Two histograms on the same edges in one panel: `labels` name the vehicle's and the flow's.
#[derive(Debug, Clone)]
pub struct HistogramPanel<'a> {
    pub caption: String,
    pub pair: &'a Pair,
    pub labels: (&'a str, &'a str),
}

/// Two overlaid histograms as fractions: vehicle in red, flow in grey.
pub(crate) fn hist_panel<DB: DrawingBackend>(
    area: &Area<DB>,
    hp: &HistogramPanel<'_>,
) -> Result<(), PlotError> {
    let pair = hp.pair;
    let e = &pair.vehicle.edges;
    let frac = |c: &[u64]| {
        let t = c.iter().sum::<u64>().max(1) as f64;
        c.iter().map(|&v| v as f64 / t).collect::<Vec<f64>>()
    };
    let (fv, ff) = (frac(&pair.vehicle.counts), frac(&pair.flow.counts));
    let top = fv
        .iter()
        .chain(&ff)
        .cloned()
        .fold(0.0f64, f64::max)
        .max(1e-6)
        * 1.1;
    let mut chart = ChartBuilder::on(area)
        .caption(&hp.caption, ("sans-serif", 13))
        .margin(5)
        .x_label_area_size(22)
        .y_label_area_size(38)
        .build_cartesian_2d(e[0]..e[e.len() - 1], 0.0..top)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style(("sans-serif", 10))
        .x_labels(5)
        .y_labels(4)
        .draw()
        .map_err(draw_err)?;
    let grey = RGBColor(120, 120, 120);
    let red = RGBColor(214, 39, 40);
    for (vals, c, name) in [(&ff, grey, hp.labels.1), (&fv, red, hp.labels.0)] {
        chart
            .draw_series(
                vals.iter().enumerate().map(|(k, &v)| {
                    Rectangle::new([(e[k], 0.0), (e[k + 1], v)], c.mix(0.45).filled())
                }),
            )
            .map_err(draw_err)?
            .label(name)
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 4), (x + 10, y + 4)], c.mix(0.45).filled())
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .label_font(("sans-serif", 10))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart(log_x: bool, points: Vec<(f64, f64)>) -> LineChart {
        LineChart {
            caption: String::new(),
            x_desc: String::new(),
            y_desc: String::new(),
            log_x,
            series: vec![Line {
                label: "s".into(),
                rgb: (0, 0, 0),
                points,
            }],
            marks: vec![],
            points_only: false,
        }
    }

    #[test]
    fn a_chart_without_finite_points_is_not_drawn() {
        assert!(!chart(false, vec![]).is_drawable());
        assert!(!chart(false, vec![(f64::NAN, 1.0), (1.0, f64::INFINITY)]).is_drawable());
        assert!(chart(false, vec![(f64::NAN, 1.0), (2.0, 1.0)]).is_drawable());
        // On a log axis x <= 0 is clamped to a tiny positive value, not lost.
        assert!(chart(true, vec![(0.0, 1.0)]).is_drawable());
        let e =
            crate::draw::png(40, 30, |root| line_panel(root, &chart(false, vec![]))).unwrap_err();
        assert!(e.0.contains("nothing to plot"), "{e}");
    }
}
