//! PNG figures (plotters): the closed-loop trajectory over the flow, coloured by energy.
//!
//! Drawn like the seed's Fig. 2 panels: the double gyre's velocity at the final time as a
//! quiver on a coarse grid, the trajectory as segments coloured by the instantaneous energy
//! `|u|^2` (colour bar on the right), the start as a circle and the goal as a cross. Several
//! tracks of one mission side by side ([`tracks_png`]): each in its own colour over the same
//! quiver, with the mission's points as numbered crosses. Every figure of the crate is
//! rendered through one frame: an RGB buffer on white with the shipped font, then PNG.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use flowguide_core::flow::{FlowField, Vec2};
use flowguide_core::lcs::{ftle::FtleField, ridges::Ridge};
use flowguide_core::mpc::MpcSettings;
use flowguide_core::sim::{Scenario, StepRecord};

use crate::PlotError;

const WIDTH: u32 = 1100;
const HEIGHT: u32 = 560;

/// A perceptually ordered colour map (viridis, by linear interpolation of 6 anchors), `s` in [0, 1].
pub fn viridis(s: f64) -> RGBColor {
    const ANCHORS: [(f64, f64, f64); 6] = [
        (68.0, 1.0, 84.0),
        (65.0, 68.0, 135.0),
        (42.0, 120.0, 142.0),
        (34.0, 168.0, 132.0),
        (122.0, 209.0, 81.0),
        (253.0, 231.0, 37.0),
    ];
    let s = if s.is_finite() {
        s.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = s * (ANCHORS.len() - 1) as f64;
    let i = (x.floor() as usize).min(ANCHORS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (ANCHORS[i], ANCHORS[i + 1]);
    let mix = |p: f64, q: f64| (p + f * (q - p)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A drawing backend's error as a [`PlotError`].
pub fn draw_err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError(format!("{e:?}"))
}

/// A vertical colour bar from 0 to `max` in `area`, coloured by `colour(fraction)`.
pub fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    max: f64,
    label_width: u32,
    label: impl Fn(&f64) -> String,
    colour: impl Fn(f64) -> RGBColor,
) -> Result<(), PlotError> {
    let mut cb = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(45)
        .margin_left(5)
        .margin_right(5)
        .y_label_area_size(0)
        .right_y_label_area_size(label_width)
        .caption(caption, ("sans-serif", 15))
        .build_cartesian_2d(0.0..1.0, 0.0..max)
        .map_err(draw_err)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(6)
        .label_style(("sans-serif", 13))
        .y_label_formatter(&label)
        .draw()
        .map_err(draw_err)?;
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let lo = max * k as f64 / steps as f64;
        let hi = max * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, lo), (1.0, hi)],
            colour(k as f64 / steps as f64).filled(),
        )
    }))
    .map_err(draw_err)?;
    Ok(())
}

/// A part of a figure.
pub(crate) type Area<DB> = DrawingArea<DB, plotters::coord::Shift>;

/// Renders `draw` into a `w x h` RGB buffer on white, the shipped font registered.
pub(crate) fn render(
    w: u32,
    h: u32,
    draw: impl FnOnce(&Area<BitMapBackend>) -> Result<(), PlotError>,
) -> Result<Vec<u8>, PlotError> {
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        crate::register_fonts();
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    Ok(buf)
}

/// [`render`] encoded as PNG.
pub(crate) fn png(
    w: u32,
    h: u32,
    draw: impl FnOnce(&Area<BitMapBackend>) -> Result<(), PlotError>,
) -> Result<Vec<u8>, PlotError> {
    encode_png(&render(w, h, draw)?, w, h)
}

/// Encodes an RGB buffer as PNG.
pub fn encode_png(buf: &[u8], w: u32, h: u32) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    let enc = image::codecs::png::PngEncoder::new(&mut out);
    image::ImageEncoder::write_image(enc, buf, w, h, image::ColorType::Rgb8).map_err(draw_err)?;
    Ok(out)
}

/// The trajectory figure as PNG bytes: `records` of a run with the MPC `mpc` in `scenario`,
/// over `flow`.
pub fn trajectory_png<F: FlowField + Clone>(
    flow: &F,
    mpc: &MpcSettings,
    scenario: &Scenario,
    records: &[StepRecord],
) -> Result<Vec<u8>, PlotError> {
    png(WIDTH, HEIGHT, |root| {
        let (main, bar) = root.split_horizontally(WIDTH - 120);
        let d = flow.domain();
        let t_end = records.last().map(|r| r.t + mpc.dt).unwrap_or(scenario.t0);
        let title = format!(
            "T_H = {}, R/Q = {}, dt = {}   (flow at t = {:.1})",
            mpc.horizon, mpc.r_over_q, mpc.dt, t_end
        );
        let mut chart = model_chart(&main, d, title)?;
        quiver(&mut chart, flow, t_end, 40)?;

        // Trajectory coloured by |u|^2.
        let emax = records
            .iter()
            .map(|r| r.ux * r.ux + r.uy * r.uy)
            .fold(0.0f64, f64::max)
            .max(1e-12);
        energy_path(&mut chart, records, emax, 3)?;
        let s = scenario.start;
        let g = scenario.goal;
        chart
            .draw_series([Circle::new((s[0], s[1]), 7, BLACK.filled())])
            .map_err(draw_err)?
            .label("start")
            .legend(|(x, y)| Circle::new((x, y), 5, BLACK.filled()));
        chart
            .draw_series([Cross::new((g[0], g[1]), 9, RED.stroke_width(3))])
            .map_err(draw_err)?
            .label("goal")
            .legend(|(x, y)| Cross::new((x, y), 6, RED.stroke_width(3)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(draw_err)?;

        colour_bar(&bar, "|u|^2", emax, 70, |v| format!("{v:.1e}"), viridis)?;
        Ok(())
    })
}

/// A chart of the domain `d` in model coordinates with its axes and `caption`.
fn model_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    d: flowguide_core::flow::Domain,
    caption: String,
) -> Result<ModelChart<'a, 'a, DB>, PlotError> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(d.x_min..d.x_max, d.y_min..d.y_max)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style(("sans-serif", 13))
        .x_desc("x (east)")
        .y_desc("y (north)")
        .draw()
        .map_err(draw_err)?;
    Ok(chart)
}

/// One track of [`tracks_png`]: its legend label, its colour (RGB) and its points (model).
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    pub label: String,
    pub rgb: (u8, u8, u8),
    pub points: Vec<Vec2>,
}

/// Several tracks over `flow`'s quiver at model time `t`, from `start` (a circle) through
/// `waypoints` (crosses numbered from 1), as PNG bytes.
pub fn tracks_png<F: FlowField + Clone>(
    flow: &F,
    t: f64,
    title: &str,
    tracks: &[Track],
    start: Vec2,
    waypoints: &[Vec2],
) -> Result<Vec<u8>, PlotError> {
    png(WIDTH, HEIGHT, |root| {
        let d = flow.domain();
        let mut chart = model_chart(root, d, format!("{title}   (flow at t = {t:.1})"))?;
        quiver(&mut chart, flow, t, 40)?;
        for tr in tracks {
            let c = RGBColor(tr.rgb.0, tr.rgb.1, tr.rgb.2);
            let pts: Vec<(f64, f64)> = tr.points.iter().map(|p| (p[0], p[1])).collect();
            chart
                .draw_series([PathElement::new(pts, c.stroke_width(3))])
                .map_err(draw_err)?
                .label(tr.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                });
        }
        chart
            .draw_series([Circle::new((start[0], start[1]), 7, BLACK.filled())])
            .map_err(draw_err)?
            .label("start")
            .legend(|(x, y)| Circle::new((x, y), 5, BLACK.filled()));
        // One cross a point, named by every item there ("1, 2").
        let mut named: Vec<(Vec2, Vec<String>)> = Vec::new();
        for (i, w) in waypoints.iter().enumerate() {
            match named.iter_mut().find(|(p, _)| p == w) {
                Some((_, names)) => names.push(format!("{}", i + 1)),
                None => named.push((*w, vec![format!("{}", i + 1)])),
            }
        }
        for (i, (w, names)) in named.iter().enumerate() {
            let s = chart
                .draw_series([Cross::new((w[0], w[1]), 9, RED.stroke_width(3))])
                .map_err(draw_err)?;
            if i == 0 {
                s.label("mission items")
                    .legend(|(x, y)| Cross::new((x, y), 6, RED.stroke_width(3)));
            }
            chart
                .draw_series([Text::new(
                    names.join(", "),
                    (w[0] + 0.02, w[1] + 0.02),
                    ("sans-serif", 16).into_font().color(&RED),
                )])
                .map_err(draw_err)?;
        }
        // The legend in the corner farthest from the start and the mission's points.
        let corners = [
            (SeriesLabelPosition::UpperLeft, [d.x_min, d.y_max]),
            (SeriesLabelPosition::UpperRight, [d.x_max, d.y_max]),
            (SeriesLabelPosition::LowerLeft, [d.x_min, d.y_min]),
            (SeriesLabelPosition::LowerRight, [d.x_max, d.y_min]),
        ];
        let clearance = |c: Vec2| {
            waypoints
                .iter()
                .chain([&start])
                .map(|p| (p[0] - c[0]).hypot(p[1] - c[1]))
                .fold(f64::INFINITY, f64::min)
        };
        let (position, _) = corners
            .into_iter()
            .max_by(|a, b| clearance(a.1).total_cmp(&clearance(b.1)))
            .expect("four corners");
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(position)
            .draw()
            .map_err(draw_err)?;
        Ok(())
    })
}

/// A chart in model coordinates.
pub type ModelChart<'a, 'b, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A grey quiver of `flow` at time `t` on `nx x nx/2` cells of the domain, over its land
/// (a flow from data: drawn where [`FlowField::place`] is not water; no arrow where the flow
/// has no value at `t`).
pub fn quiver<DB: DrawingBackend, F: FlowField + Clone>(
    chart: &mut ModelChart<'_, '_, DB>,
    flow: &F,
    t: f64,
    nx: usize,
) -> Result<(), PlotError> {
    // A flow from data draws what it has at `t` (no arrows where it has none).
    let mut flow = flow.clone();
    let _ = flow.cover(t, t);
    let flow = &flow;
    let d = flow.domain();
    let ny = (nx / 2).max(1);
    let vmax = flow.max_speed().max(1e-12);
    let cell = (d.x_max - d.x_min) / nx as f64;
    let grey = RGBColor(170, 170, 170);
    if flow.data_span().is_some() {
        let (lx, ly) = (4 * nx, 4 * ny);
        let (wx, wy) = (
            (d.x_max - d.x_min) / lx as f64,
            (d.y_max - d.y_min) / ly as f64,
        );
        let land = RGBColor(205, 190, 150);
        let cells = (0..lx)
            .flat_map(|i| (0..ly).map(move |j| (i, j)))
            .filter_map(|(i, j)| {
                let (x, y) = (d.x_min + i as f64 * wx, d.y_min + j as f64 * wy);
                (flow.place([x + 0.5 * wx, y + 0.5 * wy]) != flowguide_core::flow::Place::Water)
                    .then(|| Rectangle::new([(x, y), (x + wx, y + wy)], land.filled()))
            });
        chart.draw_series(cells).map_err(draw_err)?;
    }
    let mut arrows = Vec::new();
    for i in 0..nx {
        for j in 0..ny {
            let x = d.x_min + (i as f64 + 0.5) * (d.x_max - d.x_min) / nx as f64;
            let y = d.y_min + (j as f64 + 0.5) * (d.y_max - d.y_min) / ny as f64;
            let v = flow.velocity([x, y], t);
            if !(v[0].is_finite() && v[1].is_finite()) {
                continue;
            }
            let s = 0.9 * cell / vmax;
            let tip = (x + v[0] * s, y + v[1] * s);
            arrows.push(PathElement::new(vec![(x, y), tip], grey.stroke_width(1)));
            // Arrow head: two short segments back from the tip, at +-30 degrees.
            let (dx, dy) = (tip.0 - x, tip.1 - y);
            let len = dx.hypot(dy);
            if len > 1e-9 {
                let (ux, uy) = (dx / len, dy / len);
                let h = 0.3 * len;
                for sgn in [-1.0, 1.0] {
                    let back = (
                        tip.0 - h * (ux * 0.87 - sgn * uy * 0.5),
                        tip.1 - h * (uy * 0.87 + sgn * ux * 0.5),
                    );
                    arrows.push(PathElement::new(vec![tip, back], grey.stroke_width(1)));
                }
            }
        }
    }
    chart.draw_series(arrows).map_err(draw_err)?;
    Ok(())
}

/// The trajectory of `records` as segments coloured by `|u|^2 / emax` (viridis).
pub fn energy_path<DB: DrawingBackend>(
    chart: &mut ModelChart<'_, '_, DB>,
    records: &[StepRecord],
    emax: f64,
    width: u32,
) -> Result<(), PlotError> {
    let segs = records.windows(2).map(|w| {
        let e = w[0].ux * w[0].ux + w[0].uy * w[0].uy;
        PathElement::new(
            vec![(w[0].x, w[0].y), (w[1].x, w[1].y)],
            viridis(e / emax).stroke_width(width),
        )
    });
    chart.draw_series(segs).map_err(draw_err)?;
    Ok(())
}

/// White to `dark` by `s` in [0, 1].
fn ramp(s: f64, dark: (f64, f64, f64)) -> (f64, f64, f64) {
    let s = if s.is_finite() {
        s.clamp(0.0, 1.0)
    } else {
        0.0
    };
    (
        255.0 + s * (dark.0 - 255.0),
        255.0 + s * (dark.1 - 255.0),
        255.0 + s * (dark.2 - 255.0),
    )
}

const FTLE_BLUE: (f64, f64, f64) = (8.0, 48.0, 107.0);
const FTLE_RED: (f64, f64, f64) = (103.0, 0.0, 13.0);

/// FTLE fields painted pixel by pixel over the chart's plotting area: forward in blue,
/// backward in red, multiplied where both are given; `maxes` scale each to its darkest.
/// With `levels`, each field's shade is rounded down to that many steps (flat areas keep
/// animated GIFs small).
pub fn ftle_background<DB: DrawingBackend>(
    chart: &ModelChart<'_, '_, DB>,
    fields: &[FtleField],
    maxes: &[f64],
    levels: Option<u32>,
) -> Result<(), PlotError> {
    let g = fields[0].grid;
    let area = chart.plotting_area().strip_coord_spec();
    let (pw, ph) = area.dim_in_pixel();
    for py in 0..ph {
        let j = ((1.0 - (py as f64 + 0.5) / ph as f64) * (g.ny - 1) as f64).round() as usize;
        for px in 0..pw {
            let i = ((px as f64 + 0.5) / pw as f64 * (g.nx - 1) as f64).round() as usize;
            let mut c = (255.0, 255.0, 255.0);
            for (f, m) in fields.iter().zip(maxes) {
                let dark = if f.duration > 0.0 {
                    FTLE_BLUE
                } else {
                    FTLE_RED
                };
                let mut v = f.sigma[j * g.nx + i] / m;
                if let Some(l) = levels {
                    v = (v * l as f64).floor() / l as f64;
                }
                let r = ramp(v, dark);
                c = (c.0 * r.0 / 255.0, c.1 * r.1 / 255.0, c.2 * r.2 / 255.0);
            }
            area.draw_pixel(
                (px as i32, py as i32),
                &RGBColor(c.0 as u8, c.1 as u8, c.2 as u8),
            )
            .map_err(draw_err)?;
        }
    }
    Ok(())
}

/// FTLE fields as the seed draws them: forward (repelling) in blue, backward (attracting) in
/// red, overlaid multiplicatively when both are given; one colour bar per direction; ridges,
/// if given, in black.
pub fn ftle_png(
    fields: &[FtleField],
    ridges: &[Vec<Ridge>],
    t0: f64,
) -> Result<Vec<u8>, PlotError> {
    let (w, h) = (1100u32, 560u32);
    png(w, h, |root| {
        let bars = fields.len() as u32;
        let (main, bar_area) = root.split_horizontally(w - 110 * bars);
        let g = fields[0].grid;
        let dirs: Vec<String> = fields
            .iter()
            .map(|f| {
                let kind = if f.duration > 0.0 {
                    "forward (repelling, blue)"
                } else {
                    "backward (attracting, red)"
                };
                format!("{kind}, T = {}", f.duration)
            })
            .collect();
        let mut chart = ChartBuilder::on(&main)
            .caption(
                format!("FTLE at t0 = {t0}: {}", dirs.join("; ")),
                ("sans-serif", 17),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(g.x_min..g.x_max, g.y_min..g.y_max)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .label_style(("sans-serif", 13))
            .x_desc("x (east)")
            .y_desc("y (north)")
            .draw()
            .map_err(draw_err)?;
        let maxes: Vec<f64> = fields.iter().map(|f| f.max().max(1e-12)).collect();
        ftle_background(&chart, fields, &maxes, None)?;
        // Ridges (one list per field, if given) as black polylines.
        for list in ridges {
            for r in list {
                let pts: Vec<(f64, f64)> = r.points.iter().map(|p| (p[0], p[1])).collect();
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        pts,
                        BLACK.stroke_width(1),
                    )))
                    .map_err(draw_err)?;
            }
        }
        let parts = bar_area.split_evenly((1, fields.len()));
        for ((part, f), m) in parts.iter().zip(fields).zip(&maxes) {
            let dark = if f.duration > 0.0 {
                FTLE_BLUE
            } else {
                FTLE_RED
            };
            let caption = if f.duration > 0.0 { "fwd" } else { "bwd" };
            colour_bar(
                part,
                caption,
                *m,
                60,
                |v| format!("{v:.2}"),
                |s| {
                    let c = ramp(s, dark);
                    RGBColor(c.0 as u8, c.1 as u8, c.2 as u8)
                },
            )?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
    }
}
