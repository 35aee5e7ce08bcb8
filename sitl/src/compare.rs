//! `flowguide-mission --compare`: one mission file flown twice on the bundled vehicle, by the
//! autopilot alone and by the guidance, side by side.
//!
//! 1. **AUTO** ([`Pilot::Auto`]): the mission uploaded to the vehicle (component 1, home at
//!    item 0) through the mission protocol, as a ground station uploads it; the vehicle armed in
//!    AUTO flies it by its own navigation (straight at each point at WP_SPEED, WP_RADIUS,
//!    loiters held where it arrived), ignoring the current. No guidance runs: the baseline a
//!    user has without flowguide.
//! 2. **guidance** ([`Pilot::Guidance`]): the same items flown by the guidance's MPC.
//!
//! Each run starts from a freshly booted vehicle at `scenario.start` and flies the mission's
//! `duration` (model time units; `duration T_s` vehicle seconds): that is the **time limit** of
//! both, and an item not reached by then is [`Arrival::NotArrived`]. Each run is scored by
//! [`score()`] (the same metrics as `flowguide simulate`, in model units: `energy = sum e_m`,
//! `j_state = Q dt sum |x_m - g_m|^2`, `j_total = j_state + R energy`), with the arrival at
//! each item (the first position report within its radius, vehicle seconds after the run's
//! first step). Outputs in the output directory: `compare.json`, `compare.csv` (one row a
//! run), `compare.png` (both tracks over the current), and `auto/`, `guidance/` with each
//! run's `.tlog`s.

use std::fmt::Write as _;

use flowguide_config::Config;
use flowguide_core::flow::{Flow, Vec2};
use flowguide_core::sim::Summary;
use flowguide_guidance::GuidanceStats;
use flowguide_plot::draw::{tracks_png, Track};
use flowguide_vehicle::VehicleReport;
use serde::Serialize;

use crate::mission_run::{
    check_runnable, fly_mission, load_flow, load_plant, score, write, Arrival, MissionFile, Pilot,
    RunError, RunnerOptions,
};

/// The pilots in the order they fly.
pub const PILOTS: [Pilot; 2] = [Pilot::Auto, Pilot::Guidance];

/// One run of a comparison.
#[derive(Debug, Clone, Serialize)]
pub struct CompareRun {
    pub pilot: Pilot,
    /// Model time and position of the run's first step.
    pub t_start: f64,
    pub start: Vec2,
    /// The metrics (model units); `final_error` is in model lengths.
    pub summary: Summary,
    /// Each item's arrival, in turn.
    pub arrivals: Vec<Arrival>,
    /// The last item's arrival: whether the run got to its goal.
    pub goal: Arrival,
    /// Position reports over the run (the tick states, model).
    pub track: Vec<Vec2>,
    pub vehicle: VehicleReport,
    pub guidance: Option<GuidanceStats>,
}

/// A mission item as the table names it.
#[derive(Debug, Clone, Serialize)]
pub struct CompareItem {
    pub command: String,
    /// Its point (model).
    pub point: Vec2,
    pub radius_m: f64,
}

/// Both runs of one mission (`compare.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// The mission file as given.
    pub mission: String,
    /// Model time units flown by each run: the time limit.
    pub duration: f64,
    /// The same in vehicle seconds.
    pub time_limit_s: f64,
    pub items: Vec<CompareItem>,
    pub runs: Vec<CompareRun>,
}

/// Flies `mission` (validated against `cfg`) with each of [`PILOTS`] and writes the outputs
/// into `opts.out_dir`; `name` is how the table names the mission.
pub async fn compare(
    cfg: &Config,
    mission: &MissionFile,
    opts: &RunnerOptions,
    name: &str,
) -> Result<Comparison, RunError> {
    check_runnable(cfg)?;
    let forecast = load_flow(cfg)?;
    let truth = load_plant(cfg, &forecast)?;
    let flow = forecast.flow;
    let mut runs = Vec::new();
    for (k, pilot) in PILOTS.into_iter().enumerate() {
        let run_opts = RunnerOptions {
            out_dir: opts.out_dir.join(pilot.name()),
            ..opts.clone()
        };
        let label = format!("{}/{} {:<9}", k + 1, PILOTS.len(), pilot.name());
        let flight = fly_mission(cfg, &flow, &truth, mission, &run_opts, pilot, &label).await?;
        let (score, records) = score(cfg, &flow, &truth, mission, &flight.frames, pilot, None)?;
        let goal = *score.arrivals.last().expect("a mission has an item");
        runs.push(CompareRun {
            pilot,
            t_start: score.t_start,
            start: score.start,
            summary: score.summary,
            arrivals: score.arrivals,
            goal,
            track: records.iter().map(|r| [r.x, r.y]).collect(),
            vehicle: flight.vehicle,
            guidance: flight.guidance,
        });
    }
    let items = (0..mission.item.len())
        .map(|i| CompareItem {
            command: mission.item[i].command.clone(),
            point: mission.target(i, cfg),
            radius_m: mission.radius_m(i, cfg),
        })
        .collect();
    let c = Comparison {
        mission: name.to_string(),
        duration: mission.duration,
        time_limit_s: mission.duration * cfg.frames.time_scale_s,
        items,
        runs,
    };
    let out = &opts.out_dir;
    let json = serde_json::to_vec_pretty(&c).expect("a comparison serializes");
    write(&out.join("compare.json"), &json)?;
    write(&out.join("compare.csv"), c.csv().as_bytes())?;
    write(&out.join("compare.png"), &c.figure(cfg, &flow)?)?;
    Ok(c)
}

/// An arrival as a table cell.
fn cell(a: &Arrival) -> String {
    match a {
        Arrival::Arrived { after_s } => format!("{after_s:.0} s"),
        Arrival::NotArrived { closest_m } => format!("never ({closest_m:.1} m)"),
    }
}

/// One metric of a run's summary.
type Metric = fn(&Summary) -> f64;

/// Track colours (RGB), in [`PILOTS`]' order: AUTO orange, the guidance blue.
const COLOURS: [(u8, u8, u8); 2] = [(230, 120, 20), (30, 90, 200)];

impl Comparison {
    /// The table printed on stdout.
    pub fn table(&self) -> String {
        let mut t = String::new();
        let _ = writeln!(
            t,
            "{}: each run {} model time units = {:.0} s of vehicle time (its time limit)",
            self.mission, self.duration, self.time_limit_s
        );
        let head: Vec<&str> = self.runs.iter().map(|r| r.pilot.name()).collect();
        let w = 26;
        let _ = write!(t, "{:<w$}", "");
        for h in &head {
            let _ = write!(t, " {h:>22}");
        }
        t.push('\n');
        let rows: [(&str, Metric); 5] = [
            ("energy", |s| s.energy),
            ("j_state", |s| s.j_state),
            ("j_control", |s| s.j_control),
            ("j_total", |s| s.j_total),
            ("final error (model)", |s| s.final_error),
        ];
        for (name, f) in rows {
            let _ = write!(t, "{name:<w$}");
            for r in &self.runs {
                let _ = write!(t, " {:>22.5}", f(&r.summary));
            }
            t.push('\n');
        }
        for (i, it) in self.items.iter().enumerate() {
            let name = format!(
                "{} {} ({:.2}, {:.2})",
                i + 1,
                it.command,
                it.point[0],
                it.point[1]
            );
            let _ = write!(t, "{name:<w$}");
            for r in &self.runs {
                let _ = write!(t, " {:>22}", cell(&r.arrivals[i]));
            }
            t.push('\n');
        }
        let _ = write!(t, "{:<w$}", "goal");
        for r in &self.runs {
            let g = if r.goal.arrived() {
                "arrived"
            } else {
                "not arrived"
            };
            let _ = write!(t, " {g:>22}");
        }
        t.push('\n');
        t
    }

    /// One row a run: the metrics, the goal's outcome and time, each item's time (empty when
    /// not arrived) and closest approach.
    pub fn csv(&self) -> String {
        let mut t =
            String::from("pilot,energy,j_state,j_control,j_total,final_error,goal,time_to_goal_s");
        for i in 1..=self.items.len() {
            let _ = write!(t, ",item{i}_s,item{i}_closest_m");
        }
        t.push('\n');
        for r in &self.runs {
            let s = &r.summary;
            let time = |a: &Arrival| match a {
                Arrival::Arrived { after_s } => (format!("{after_s}"), String::new()),
                Arrival::NotArrived { closest_m } => (String::new(), format!("{closest_m}")),
            };
            let goal = if r.goal.arrived() {
                "arrived"
            } else {
                "not_arrived"
            };
            let _ = write!(
                t,
                "{},{},{},{},{},{},{goal},{}",
                r.pilot.name(),
                s.energy,
                s.j_state,
                s.j_control,
                s.j_total,
                s.final_error,
                time(&r.goal).0
            );
            for a in &r.arrivals {
                let (s, c) = time(a);
                let _ = write!(t, ",{s},{c}");
            }
            t.push('\n');
        }
        t
    }

    /// Both tracks over the current at the runs' last step, with the mission's points.
    pub fn figure(&self, cfg: &Config, flow: &Flow) -> Result<Vec<u8>, RunError> {
        let tracks: Vec<Track> = self
            .runs
            .iter()
            .zip(COLOURS)
            .map(|(r, rgb)| Track {
                label: format!("{} (energy {:.3})", r.pilot.name(), r.summary.energy),
                rgb,
                points: r.track.clone(),
            })
            .collect();
        let t_end = self.runs.first().map_or(cfg.frames.t0, |r| r.t_start) + self.duration;
        let points: Vec<Vec2> = self.items.iter().map(|i| i.point).collect();
        let start = self.runs.first().map_or(cfg.scenario.start, |r| r.start);
        let name = std::path::Path::new(&self.mission)
            .file_name()
            .map_or(self.mission.clone(), |n| n.to_string_lossy().into_owned());
        let title = format!("{name}: AUTO against the guidance");
        tracks_png(flow, t_end, &title, &tracks, start, &points)
            .map_err(|e| RunError::Other(e.to_string()))
    }
}
