//! The seed paper's figures (`flowguide plot`), laid out from [`crate::panels`]: each takes
//! the data its caller computed (runs, series, fronts, FTLE fields) and returns PNG bytes,
//! the animation GIF bytes.
//!
//! | function | seed | layout |
//! |---|---|---|
//! | [`panels_and_cost_png`] | Figs. 2, 3 | trajectory panels (3 a row, colour bar of `|u|^2`) above one cost chart |
//! | [`ridge_png`] | Fig. 4 | FTLE with the forecast bundle and the run so far; energy and forecast costs around the snapshot |
//! | [`orbit_png`] | Fig. 5 | the settled orbit in a square window; its amplitude spectrum |
//! | [`frequency_png`] | Fig. 6 | orbit panels (3 a row) with one colour bar |
//! | [`pareto_png`] | Fig. 7 | scatter, fronts and knees per panel (3 a row), colour = T_H |
//! | [`histograms_png`] | Fig. 8 | a column per run: four histogram panels above its trajectory |
//! | [`Animation`] | Fig. 1 | GIF frames: the run over the moving FTLE field with its forecast |
//!
//! Axes are model units (x east, y north) unless a chart says otherwise.

use plotters::prelude::*;

use flowguide_core::flow::{Domain, FlowField, Vec2};
use flowguide_core::lcs::ftle::FtleField;
use flowguide_core::sim::StepRecord;

use crate::draw::{colour_bar, draw_err, energy_path, ftle_background, png, render, viridis};
use crate::panels::{
    dashed_plan, domain_chart, goal_cross, hist_panel, line_panel, max_energy, trajectory_panel,
    whole_domain, HistogramPanel, LineChart, TrajectoryPanel,
};
use crate::PlotError;

/// The `|u|^2` colour bar's labels.
fn energy_label(v: &f64) -> String {
    format!("{v:.3}")
}

/// Trajectory panels (3 a row) with a colour bar of `|u|^2`, above one cost chart.
pub fn panels_and_cost_png<F: FlowField + Clone>(
    panels: &[TrajectoryPanel<'_, F>],
    cost: &LineChart,
) -> Result<Vec<u8>, PlotError> {
    let cols = 3usize;
    let rows = panels.len().div_ceil(cols);
    let (pw, ph) = (520u32, 290u32);
    let (w, h) = (pw * cols as u32 + 90, ph * rows as u32 + 330);
    let emax = max_energy(panels.iter().map(|p| p.records));
    png(w, h, |root| {
        let (top, bottom) = root.split_vertically(ph * rows as u32);
        let (grid, bar) = top.split_horizontally(w - 90);
        let cells = grid.split_evenly((rows, cols));
        for (cell, p) in cells.iter().zip(panels) {
            trajectory_panel(cell, p, emax)?;
        }
        colour_bar(&bar, "|u|^2", emax, 60, energy_label, viridis)?;
        line_panel(&bottom, cost)
    })
}

/// The snapshot of a run at a repelling-ridge crossing (seed Fig. 4).
#[derive(Debug, Clone)]
pub struct RidgeFigure<'a> {
    pub title: String,
    pub domain: Domain,
    /// The forward and backward FTLE fields at the snapshot.
    pub fields: &'a [FtleField],
    pub records: &'a [StepRecord],
    /// The snapshot's step in `records`.
    pub now: usize,
    pub goal: Vec2,
    /// `|u|^2` around the snapshot.
    pub energy: LineChart,
    /// The costs along each step's forecast around the snapshot.
    pub forecast_cost: LineChart,
}

/// FTLE (left) under the forecasts of the 20 steps before the snapshot (every 4th, light to
/// dark orange), the snapshot's forecast dashed and the run so far; right, the two charts.
pub fn ridge_png(f: &RidgeFigure<'_>) -> Result<Vec<u8>, PlotError> {
    let maxes: Vec<f64> = f.fields.iter().map(|x| x.max().max(1e-12)).collect();
    let (w, h) = (1500u32, 640u32);
    let (records, m_star) = (f.records, f.now);
    png(w, h, |root| {
        let (left, right) = root.split_horizontally(900);
        let mut chart = whole_domain(&left, &f.title, f.domain)?;
        ftle_background(&chart, f.fields, &maxes, None)?;
        // The bundle: forecasts of the steps before the snapshot, light to dark.
        let first = m_star.saturating_sub(20);
        for m in (first..=m_star).step_by(4) {
            if let Some(p) = &records[m].predicted {
                let shade = 200 - (150 * (m - first) / (m_star - first).max(1)) as u8;
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        p.iter().map(|q| (q[0], q[1])).collect::<Vec<_>>(),
                        RGBColor(255, shade, 0).stroke_width(1),
                    )))
                    .map_err(draw_err)?;
            }
        }
        if let Some(p) = &records[m_star].predicted {
            dashed_plan(&mut chart, p)?;
        }
        let past: Vec<(f64, f64)> = records[..=m_star].iter().map(|r| (r.x, r.y)).collect();
        chart
            .draw_series(std::iter::once(PathElement::new(
                past,
                BLACK.stroke_width(2),
            )))
            .map_err(draw_err)?;
        let now = &records[m_star];
        chart
            .draw_series([Circle::new((now.x, now.y), 6, BLACK.filled())])
            .map_err(draw_err)?;
        goal_cross(&mut chart, f.goal, 7)?;

        let (rt, rb) = right.split_vertically(h / 2);
        line_panel(&rt, &f.energy)?;
        line_panel(&rb, &f.forecast_cost)
    })
}

/// A settled orbit (seed Fig. 5).
#[derive(Debug, Clone)]
pub struct OrbitFigure<'a> {
    pub caption: String,
    /// The settled part of the run.
    pub settled: &'a [StepRecord],
    pub goal: Vec2,
    /// The spectrum of `|u|^2` over the settled part.
    pub spectrum: LineChart,
}

/// The settled orbit coloured by `|u|^2` in a square window around it and the goal (left),
/// the spectrum (right).
pub fn orbit_png(f: &OrbitFigure<'_>) -> Result<Vec<u8>, PlotError> {
    let settled = f.settled;
    let emax = max_energy([settled]);
    png(1400, 560, |root| {
        let (left, right) = root.split_horizontally(700);
        let (l, bar) = left.split_horizontally(610);
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for r in settled {
            x0 = x0.min(r.x);
            x1 = x1.max(r.x);
            y0 = y0.min(r.y);
            y1 = y1.max(r.y);
        }
        let g = f.goal;
        x0 = x0.min(g[0]);
        x1 = x1.max(g[0]);
        y0 = y0.min(g[1]);
        y1 = y1.max(g[1]);
        // Equal scales: a square window around the orbit.
        let half = 0.55 * (x1 - x0).max(y1 - y0).max(1e-3);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let mut chart = domain_chart(
            &l,
            &f.caption,
            (cx - half, cx + half),
            (cy - half, cy + half),
        )?;
        energy_path(&mut chart, settled, emax, 2)?;
        goal_cross(&mut chart, g, 7)?;
        colour_bar(&bar, "|u|^2", emax, 55, energy_label, viridis)?;
        line_panel(&right, &f.spectrum)
    })
}

/// One panel of [`frequency_png`]: a run in grey, its settled part coloured by `|u|^2`.
#[derive(Debug, Clone)]
pub struct OrbitPanel<'a> {
    pub caption: String,
    pub domain: Domain,
    pub records: &'a [StepRecord],
    /// The first settled step.
    pub settled_from: usize,
    pub goal: Vec2,
}

/// Orbit panels (3 a row) with one colour bar of `|u|^2` over all runs.
pub fn frequency_png(panels: &[OrbitPanel<'_>]) -> Result<Vec<u8>, PlotError> {
    let cols = 3usize;
    let rows = panels.len().div_ceil(cols);
    let emax = max_energy(panels.iter().map(|p| p.records));
    let (pw, ph) = (500u32, 290u32);
    png(pw * cols as u32 + 90, ph * rows as u32, |root| {
        let (grid, bar) = root.split_horizontally(pw * cols as u32);
        for (cell, p) in grid.split_evenly((rows, cols)).iter().zip(panels) {
            let mut chart = whole_domain(cell, &p.caption, p.domain)?;
            let all: Vec<(f64, f64)> = p.records.iter().map(|q| (q.x, q.y)).collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    all,
                    RGBColor(200, 200, 200).stroke_width(1),
                )))
                .map_err(draw_err)?;
            energy_path(&mut chart, &p.records[p.settled_from..], emax, 2)?;
            goal_cross(&mut chart, p.goal, 6)?;
        }
        colour_bar(&bar, "|u|^2", emax, 60, energy_label, viridis)
    })
}

/// A Pareto front of one horizon: its points (state error, energy axis value) and its knee.
#[derive(Debug, Clone, PartialEq)]
pub struct Front {
    pub horizon: f64,
    pub line: Vec<(f64, f64)>,
    pub knee: Option<(f64, f64)>,
}

/// One panel of [`pareto_png`]; points are `(state error, energy axis value, T_H)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ParetoPanel {
    pub caption: String,
    pub points: Vec<(f64, f64, f64)>,
    pub fronts: Vec<Front>,
    /// Runs ringed.
    pub rings: Vec<(f64, f64, f64)>,
}

/// Energy against state error (seed Fig. 7).
#[derive(Debug, Clone, PartialEq)]
pub struct ParetoFigure {
    pub panels: Vec<ParetoPanel>,
    /// The energy axis holds `log10` of the energy (labelled as values).
    pub log_y: bool,
    pub x_desc: String,
    pub y_desc: String,
    /// The smallest and largest horizon (the colour scale).
    pub horizons: (f64, f64),
}

/// Pareto panels (3 a row): runs as faint dots, each horizon's front as a line with its knee
/// ringed in black, the asked runs ringed; colour = T_H (bar on the right).
pub fn pareto_png(f: &ParetoFigure) -> Result<Vec<u8>, PlotError> {
    let (hmin, hmax) = f.horizons;
    let log_y = f.log_y;
    let colour = |h: f64| {
        viridis(if hmax > hmin {
            (h - hmin) / (hmax - hmin)
        } else {
            0.5
        })
    };
    let cols = f.panels.len().min(3);
    let nrows = f.panels.len().div_ceil(cols);
    let (pw, ph) = (620u32, 480u32);
    png(pw * cols as u32 + 90, ph * nrows as u32, |root| {
        let (grid, bar) = root.split_horizontally(pw * cols as u32);
        for (cell, panel) in grid.split_evenly((nrows, cols)).iter().zip(&f.panels) {
            let pts = &panel.points;
            let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for &(x, y, _) in pts {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
            let pad = if log_y {
                0.1
            } else {
                0.03 * (y1 - y0).max(1e-9)
            };
            let (x0, y0) = if log_y {
                (x0 * 0.95, y0 - pad)
            } else {
                (0.0, 0.0)
            };
            let mut chart = ChartBuilder::on(cell)
                .caption(&panel.caption, ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(35)
                .y_label_area_size(55)
                .build_cartesian_2d(x0..(x1 * 1.03), y0..(y1 + pad))
                .map_err(draw_err)?;
            let fmt = |v: &f64| {
                if !log_y {
                    return format!("{v:.2}");
                }
                let e = 10f64.powf(*v);
                if e >= 0.01 {
                    format!("{e:.2}")
                } else {
                    format!("{e:.0e}")
                }
            };
            chart
                .configure_mesh()
                .light_line_style(RGBColor(235, 235, 235))
                .label_style(("sans-serif", 12))
                .x_desc(f.x_desc.as_str())
                .y_desc(f.y_desc.as_str())
                .y_label_formatter(&fmt)
                .draw()
                .map_err(draw_err)?;
            chart
                .draw_series(
                    pts.iter()
                        .map(|&(x, y, h)| Circle::new((x, y), 2, colour(h).mix(0.5).filled())),
                )
                .map_err(draw_err)?;
            for fr in &panel.fronts {
                chart
                    .draw_series(LineSeries::new(
                        fr.line.clone(),
                        colour(fr.horizon).stroke_width(2),
                    ))
                    .map_err(draw_err)?;
                if let Some(k) = fr.knee {
                    chart
                        .draw_series([Circle::new(k, 5, BLACK.stroke_width(2))])
                        .map_err(draw_err)?;
                }
            }
            for &(x, y, h) in &panel.rings {
                chart
                    .draw_series([
                        Circle::new((x, y), 9, BLACK.stroke_width(2)),
                        Circle::new((x, y), 4, colour(h).filled()),
                    ])
                    .map_err(draw_err)?;
            }
        }
        colour_bar(
            &bar,
            "T_H",
            hmax,
            55,
            |v| format!("{v:.1}"),
            |s| {
                viridis(if hmax > hmin {
                    (s * hmax - hmin) / (hmax - hmin)
                } else {
                    0.5
                })
            },
        )
    })
}

/// One column of [`histograms_png`]: four histogram panels above the run's trajectory.
#[derive(Debug, Clone)]
pub struct HistogramColumn<'a, F> {
    pub histograms: [HistogramPanel<'a>; 4],
    pub trajectory: TrajectoryPanel<'a, F>,
}

/// A column per run (seed Fig. 8): its four histogram panels, then its trajectory coloured by
/// `|u|^2` on the scale of all columns.
pub fn histograms_png<F: FlowField + Clone>(
    columns: &[HistogramColumn<'_, F>],
) -> Result<Vec<u8>, PlotError> {
    let cols = columns.len();
    let emax = max_energy(columns.iter().map(|c| c.trajectory.records));
    let (pw, ph) = (400u32, 200u32);
    png(pw * cols as u32, ph * 5, |root| {
        let cells = root.split_evenly((5, cols));
        for (k, c) in columns.iter().enumerate() {
            for (row, hp) in c.histograms.iter().enumerate() {
                hist_panel(&cells[row * cols + k], hp)?;
            }
            trajectory_panel(&cells[4 * cols + k], &c.trajectory, emax)?;
        }
        Ok(())
    })
}

/// One frame of the [`Animation`].
#[derive(Debug, Clone)]
pub struct AnimationFrame<'a> {
    pub title: String,
    pub domain: Domain,
    /// The forward and backward FTLE fields at the frame's time.
    pub fields: &'a [FtleField],
    /// The track drawn (the last steps up to now), coloured by `|u|^2 / emax`.
    pub past: &'a [StepRecord],
    pub emax: f64,
    /// The forecast at this step, dashed.
    pub predicted: Option<&'a [Vec2]>,
    pub now: Vec2,
    pub goal: Vec2,
}

/// An animated GIF (repeating), frame by frame.
pub struct Animation {
    delay_ms: u32,
    frames: Vec<image::Frame>,
}

impl Animation {
    /// A frame's size in pixels.
    const SIZE: (u32, u32) = (640, 350);

    /// An empty animation showing each frame for `delay_ms` milliseconds.
    pub fn new(delay_ms: u32, capacity: usize) -> Self {
        Animation {
            delay_ms,
            frames: Vec::with_capacity(capacity),
        }
    }

    /// Draws and appends a frame: the FTLE fields (8 shades), the track, the forecast, now
    /// (a circle) and the goal (a cross).
    pub fn push(&mut self, f: &AnimationFrame<'_>) -> Result<(), PlotError> {
        let (w, h) = Self::SIZE;
        let maxes: Vec<f64> = f.fields.iter().map(|x| x.max().max(1e-12)).collect();
        let buf = render(w, h, |root| {
            let mut chart = whole_domain(root, &f.title, f.domain)?;
            ftle_background(&chart, f.fields, &maxes, Some(8))?;
            energy_path(&mut chart, f.past, f.emax, 3)?;
            if let Some(p) = f.predicted {
                dashed_plan(&mut chart, p)?;
            }
            chart
                .draw_series([Circle::new((f.now[0], f.now[1]), 6, BLACK.filled())])
                .map_err(draw_err)?;
            goal_cross(&mut chart, f.goal, 7)
        })?;
        let rgba: Vec<u8> = buf
            .chunks(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect();
        let img = image::RgbaImage::from_raw(w, h, rgba)
            .ok_or_else(|| PlotError("frame buffer size".into()))?;
        self.frames.push(image::Frame::from_parts(
            img,
            0,
            0,
            image::Delay::from_numer_denom_ms(self.delay_ms, 1),
        ));
        Ok(())
    }

    /// The GIF bytes.
    pub fn encode(self) -> Result<Vec<u8>, PlotError> {
        let mut out = Vec::new();
        {
            let mut enc = image::codecs::gif::GifEncoder::new_with_speed(&mut out, 10);
            enc.set_repeat(image::codecs::gif::Repeat::Infinite)
                .map_err(draw_err)?;
            enc.encode_frames(self.frames).map_err(draw_err)?;
        }
        Ok(out)
    }
}
