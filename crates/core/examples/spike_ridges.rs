//! The seed's closing idea tried: do the closed loop's energy spikes locate the repelling LCS
//! in space better than chance (docs/reproduction.md, "Locating LCS from energy use")?
//!
//! Runs: the seed's MPC (T_H 4) from 40 starts drawn uniformly over the domain (seeds 1-40),
//! to the seed's goal (0.5, 0.5), 80 time units, at R/Q 3, 25 and 100. Spikes: local maxima
//! of `|u|^2` above `mean + 1 std`, at least 1 time unit apart (row 14's rule). Ridges:
//! second-derivative crests above half the maximum of the forward FTLE `sigma` at `|T|` = 5
//! and 15 (row 14's fields), on 201 x 101 nodes, a frame every 0.1 over one gyre period (the
//! flow is periodic: the frame of `t` is that of `t mod 10`). For every step, the vehicle's
//! distance to the nearest ridge of its frame; the statistic is the fraction of spikes within
//! 0.1 (a tenth of the domain's height) against 100 000 baselines of two kinds
//! (`flowguide_core::analysis::lcs::spatial_alignment`): each run's spikes moved along its track
//! by a circular shift, or kept in place against the ridges of another frame of the period.
//!
//! Run: `cargo run --release -p flowguide-core --example spike_ridges [FIRST_SEED]` (seeds
//! `FIRST_SEED..FIRST_SEED + 40`, default 1; 41 gives the replication of the docs).

use rayon::prelude::*;

use flowguide_core::analysis::lcs::{spatial_alignment, AlignSettings, Baseline, TrackDistances};
use flowguide_core::flow::{Flow, FlowField};
use flowguide_core::lcs::ftle::{ftle, Grid, Measure, DEFAULT_STEP};
use flowguide_core::lcs::ridges::{distance_to_ridges, extract, Ridge, RidgeSettings};
use flowguide_core::mpc::{MpcSettings, NoClock};
use flowguide_core::random::SplitMix64;
use flowguide_core::sim::{simulate, Scenario};

/// Runs (seeds `first..first + RUNS`), each from its own random start.
const RUNS: u64 = 40;
/// The R/Q tested.
const R_OVER_Q: [f64; 3] = [3.0, 25.0, 100.0];
/// FTLE integration times |T| (forward: repelling structures).
const FTLE_TIMES: [f64; 2] = [5.0, 15.0];
/// A spike counts as on a ridge within this distance (model length).
const RADIUS: f64 = 0.1;
/// Radii reported beside it (not tested).
const OTHER_RADII: [f64; 2] = [0.05, 0.2];
/// Frames over one period.
const FRAMES: usize = 100;
/// Shifted baselines.
const SHUFFLES: usize = 100_000;

fn main() {
    let first: u64 = match std::env::args().nth(1) {
        Some(a) => a.parse().unwrap_or_else(|_| {
            eprintln!("spike_ridges: FIRST_SEED must be a whole number, got {a:?}");
            std::process::exit(2)
        }),
        None => 1,
    };
    let flow = Flow::default();
    let period = 2.0 * std::f64::consts::PI / flow.forcing_omega().expect("periodic");
    let frame_step = period / FRAMES as f64;
    let grid = Grid::over(flow.domain(), 201, 101);
    let d = flow.domain();
    let ridges: Vec<(f64, Vec<Vec<Ridge>>)> = FTLE_TIMES
        .iter()
        .map(|&time| {
            let frames = (0..FRAMES)
                .into_par_iter()
                .map(|k| {
                    let f = ftle(&flow, &grid, k as f64 * frame_step, time, DEFAULT_STEP)
                        .in_measure(Measure::Exponent);
                    extract(&f, &RidgeSettings::default())
                })
                .collect();
            (time, frames)
        })
        .collect();
    let frame = |t: f64| ((t.rem_euclid(period) / frame_step).round() as usize) % FRAMES;

    println!("| R/Q | FTLE \\|T\\| | baseline | runs | spikes | within {RADIUS} of a ridge | by chance | p | median distance | by chance | within {:?} (by chance) |", OTHER_RADII);
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for &rq in &R_OVER_Q {
        let s = MpcSettings {
            horizon: 4.0,
            r_over_q: rq,
            ..Default::default()
        };
        let runs: Vec<_> = (first..first + RUNS)
            .into_par_iter()
            .map(|seed| {
                let mut g = SplitMix64(seed);
                let start = [
                    d.x_min + g.next_f64() * (d.x_max - d.x_min),
                    d.y_min + g.next_f64() * (d.y_max - d.y_min),
                ];
                let sc = Scenario {
                    start,
                    ..Default::default()
                };
                simulate(&flow, &s, &sc, &NoClock, false, &mut |_, _| {}).records
            })
            .collect();
        for (time, frames) in &ridges {
            let tracks: Vec<TrackDistances> = runs
                .par_iter()
                .map(|rec| {
                    let t: Vec<f64> = rec.iter().map(|r| r.t).collect();
                    let e: Vec<f64> = rec.iter().map(|r| r.ux * r.ux + r.uy * r.uy).collect();
                    let dist = rec
                        .iter()
                        .map(|r| distance_to_ridges([r.x, r.y], &frames[frame(r.t)]))
                        .collect();
                    TrackDistances::new(&t, &e, dist, &AlignSettings::default()).with_frames(
                        FRAMES,
                        |m, o| {
                            let r = &rec[m];
                            distance_to_ridges([r.x, r.y], &frames[(frame(r.t) + o) % FRAMES])
                        },
                    )
                })
                .collect();
            for baseline in [Baseline::TrackShift, Baseline::FrameShift] {
                let a = spatial_alignment(&tracks, baseline, RADIUS, SHUFFLES, 1);
                let others: Vec<String> = OTHER_RADII
                    .iter()
                    .map(|&r| {
                        let o = spatial_alignment(&tracks, baseline, r, 2000, 1);
                        format!("{:.2} ({:.2})", o.near_fraction, o.baseline_fraction)
                    })
                    .collect();
                println!(
                    "| {rq} | {time} | {baseline:?} | {} | {} | {:.3} | {:.3} | {:.2e} | {:.3} | {:.3} | {} |",
                    a.runs,
                    a.spikes,
                    a.near_fraction,
                    a.baseline_fraction,
                    a.p_value,
                    a.median_distance,
                    a.baseline_median_distance,
                    others.join(", ")
                );
            }
        }
    }
}
