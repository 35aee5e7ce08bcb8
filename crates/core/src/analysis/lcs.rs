//! Energy spikes against repelling-ridge crossings.
//!
//! Spikes are local maxima of the instantaneous energy `e_m = |u_m|^2` above
//! `mean(e) + z * std(e)`, at least `min_separation` (model time) apart (the larger kept).
//! A spike is *aligned* when a crossing lies within `window` (model time) of it. The statistic
//! is the aligned fraction; its baseline shifts every crossing time by one common offset,
//! circularly over the run's span, for `shuffles` offsets drawn by a fixed-seed generator, so
//! the crossings keep their spacing but lose their timing. The p-value is
//! `(1 + #{baseline >= observed}) / (1 + shuffles)`.
//!
//! The same test runs on the cost along each step's predicted horizon (the seed's Fig. 4,
//! second panel: its `J_u` and `J_e` summed "only along the forward dashed line"), from runs
//! that kept their plans (`simulate --predictions`), [`horizon_costs`]:
//!
//! ```text
//! J_u(m) = R dt sum_{k<N} |u_{m,k}|^2      J_e(m) = Q dt sum_{k<N} |x_{m,k} - g|^2
//! ```
//!
//! (`u_{m,k}`, `x_{m,k}`: step `m`'s planned controls and predicted states, model units).
//!
//! **In space** ([`spatial_alignment`]: the seed's closing idea, that energy use could map the
//! LCS): over many runs, with `d_m` the distance from the vehicle at step `m` to the nearest
//! repelling ridge of the frame at `t_m` (model length), the statistic is the fraction of
//! spikes with `d <= radius`. Its baseline moves each run's spikes by a circular offset of
//! whole steps, drawn for each run independently, so a spike is replaced by another point of
//! the same track with that point's own frame: where the vehicle goes and how close its track
//! comes to ridges stay, only which points spike is lost ([`Baseline::TrackShift`]). A
//! stricter baseline keeps each spike where it is and reads the ridges of another frame of
//! the flow's period, one offset of whole frames for each run ([`Baseline::FrameShift`]):
//! where spikes happen stays, only when the ridges are there is lost. `p = (1 + #{baseline >=
//! observed}) / (1 + shuffles)`.

use serde::{Deserialize, Serialize};

use crate::mpc::MpcSettings;
use crate::random::SplitMix64;
use crate::sim::StepRecord;

/// Thresholds of the alignment statistic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignSettings {
    /// Spike threshold in standard deviations above the mean. Default 1.
    pub z: f64,
    /// Smallest time between two spikes (model time). Default 1.
    pub min_separation: f64,
    /// Largest spike-to-crossing time that counts as aligned (model time). Default 0.5.
    pub window: f64,
    /// Shifted baselines. Default 1000.
    pub shuffles: usize,
    /// Seed of the shift generator. Default 1.
    pub seed: u64,
}

impl Default for AlignSettings {
    fn default() -> Self {
        Self {
            z: 1.0,
            min_separation: 1.0,
            window: 0.5,
            shuffles: 1000,
            seed: 1,
        }
    }
}

/// The statistic and its baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Alignment {
    /// Spike times.
    pub spikes: Vec<f64>,
    pub crossings: usize,
    /// Fraction of spikes with a crossing within the window.
    pub aligned_fraction: f64,
    /// Mean aligned fraction over the shifted baselines.
    pub baseline_fraction: f64,
    pub p_value: f64,
}

/// The costs `(J_u, J_e)` along each step's predicted horizon (see the module header) for
/// the MPC `s` and goal `g`; `None` unless every record kept its plan.
pub fn horizon_costs(
    records: &[StepRecord],
    s: &MpcSettings,
    g: [f64; 2],
) -> Option<(Vec<f64>, Vec<f64>)> {
    let (mut ju, mut je) = (Vec::with_capacity(records.len()), Vec::new());
    for r in records {
        let (x, u) = (r.predicted.as_ref()?, r.predicted_controls.as_ref()?);
        ju.push(s.r() * s.dt * u.iter().map(|v| v[0] * v[0] + v[1] * v[1]).sum::<f64>());
        je.push(
            s.q * s.dt
                * x.iter()
                    .take(u.len())
                    .map(|p| (p[0] - g[0]).powi(2) + (p[1] - g[1]).powi(2))
                    .sum::<f64>(),
        );
    }
    Some((ju, je))
}

/// Spike times of the energy series `(t_m, e_m)`.
pub fn spikes(t: &[f64], e: &[f64], s: &AlignSettings) -> Vec<f64> {
    let n = e.len().min(t.len());
    if n < 3 {
        return Vec::new();
    }
    let mean = e[..n].iter().sum::<f64>() / n as f64;
    let var = e[..n].iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
    let thr = mean + s.z * var.sqrt();
    let mut cands: Vec<usize> = (1..n - 1)
        .filter(|&m| e[m] > thr && e[m] >= e[m - 1] && e[m] > e[m + 1])
        .collect();
    // Strongest first; keep a candidate only if no kept spike is within the separation.
    cands.sort_by(|&a, &b| e[b].total_cmp(&e[a]).then(a.cmp(&b)));
    let mut kept: Vec<f64> = Vec::new();
    for m in cands {
        if kept.iter().all(|&k| (k - t[m]).abs() >= s.min_separation) {
            kept.push(t[m]);
        }
    }
    kept.sort_by(f64::total_cmp);
    kept
}

fn aligned(spikes: &[f64], crossings: &[f64], window: f64) -> f64 {
    if spikes.is_empty() {
        return 0.0;
    }
    let hit = spikes
        .iter()
        .filter(|&&s| crossings.iter().any(|&c| (c - s).abs() <= window))
        .count();
    hit as f64 / spikes.len() as f64
}

/// The alignment of the energy series `(t, e)` with the crossing times.
pub fn alignment(t: &[f64], e: &[f64], crossings: &[f64], s: &AlignSettings) -> Alignment {
    let sp = spikes(t, e, s);
    let observed = aligned(&sp, crossings, s.window);
    let (t0, t1) = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(0.0),
    );
    let span = (t1 - t0).max(f64::MIN_POSITIVE);
    let mut rng = SplitMix64(s.seed);
    let mut sum = 0.0;
    let mut at_least = 0usize;
    let mut shifted = vec![0.0; crossings.len()];
    for _ in 0..s.shuffles {
        let off = rng.next_f64() * span;
        for (d, &c) in shifted.iter_mut().zip(crossings) {
            *d = t0 + (c - t0 + off).rem_euclid(span);
        }
        let b = aligned(&sp, &shifted, s.window);
        sum += b;
        if b >= observed {
            at_least += 1;
        }
    }
    Alignment {
        crossings: crossings.len(),
        aligned_fraction: observed,
        baseline_fraction: if s.shuffles > 0 {
            sum / s.shuffles as f64
        } else {
            f64::NAN
        },
        p_value: (1 + at_least) as f64 / (1 + s.shuffles) as f64,
        spikes: sp,
    }
}

/// One run's track against the ridges: `distance[m]` from the vehicle at step `m` to the
/// nearest ridge of its frame (model length), the steps where the energy spikes, and for each
/// spike its distance to the ridges of every frame of the period, `by_offset[s][o]` for the
/// frame `o` after its own (empty unless [`TrackDistances::with_frames`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackDistances {
    pub distance: Vec<f64>,
    pub spikes: Vec<usize>,
    pub by_offset: Vec<Vec<f64>>,
}

impl TrackDistances {
    /// The spikes of the energy series `(t, e)` as steps, beside the distances.
    pub fn new(t: &[f64], e: &[f64], distance: Vec<f64>, s: &AlignSettings) -> Self {
        let spikes = spikes(t, e, s)
            .iter()
            .filter_map(|&ts| t.iter().position(|&tm| tm == ts))
            .collect();
        Self {
            distance,
            spikes,
            by_offset: Vec::new(),
        }
    }

    /// Adds each spike's distance to the ridges of the `frames` frames after its own:
    /// `at(m, o)` for step `m` and offset `o` (`at(m, 0)` is `distance[m]`).
    pub fn with_frames(mut self, frames: usize, at: impl Fn(usize, usize) -> f64) -> Self {
        self.by_offset = self
            .spikes
            .iter()
            .map(|&m| (0..frames).map(|o| at(m, o)).collect())
            .collect();
        self
    }
}

/// What a spike is replaced by in the baseline (see the module header).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Baseline {
    /// Another point of the same track, with its own frame.
    TrackShift,
    /// The same point, against another frame's ridges.
    FrameShift,
}

/// The spikes of many runs located against the ridges in space (see the module header).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpatialAlignment {
    pub runs: usize,
    pub spikes: usize,
    /// Fraction of spikes within `radius` of a ridge.
    pub near_fraction: f64,
    /// Its mean over the baselines.
    pub baseline_fraction: f64,
    /// Median spike-to-ridge distance, and the mean over the baselines of theirs.
    pub median_distance: f64,
    pub baseline_median_distance: f64,
    pub p_value: f64,
}

/// The fraction within `radius` and the median of the spikes' distances, the spikes of run
/// `r` read at offset `offsets[r]`.
fn near(runs: &[TrackDistances], baseline: Baseline, offsets: &[usize], radius: f64) -> (f64, f64) {
    let mut d: Vec<f64> = runs
        .iter()
        .zip(offsets)
        .flat_map(|(r, &o)| {
            r.spikes
                .iter()
                .enumerate()
                .map(move |(k, &m)| match baseline {
                    Baseline::TrackShift => r.distance[(m + o) % r.distance.len()],
                    Baseline::FrameShift => r.by_offset[k][o],
                })
        })
        .collect();
    if d.is_empty() {
        return (0.0, f64::NAN);
    }
    let hit = d.iter().filter(|&&x| x <= radius).count() as f64 / d.len() as f64;
    d.sort_by(f64::total_cmp);
    (hit, d[d.len() / 2])
}

/// The fraction of the runs' spikes within `radius` of a ridge against `shuffles` baselines
/// (generator seed `seed`), one offset drawn per run: of steps along its track, or of frames
/// (runs without `by_offset` have none to draw: use [`TrackDistances::with_frames`]).
pub fn spatial_alignment(
    runs: &[TrackDistances],
    baseline: Baseline,
    radius: f64,
    shuffles: usize,
    seed: u64,
) -> SpatialAlignment {
    let zero = vec![0; runs.len()];
    let (observed, median) = near(runs, Baseline::TrackShift, &zero, radius);
    let span = |r: &TrackDistances| match baseline {
        Baseline::TrackShift => r.distance.len(),
        Baseline::FrameShift => r.by_offset.first().map_or(1, Vec::len),
    };
    let mut rng = SplitMix64(seed);
    let (mut sum, mut sum_median, mut at_least) = (0.0, 0.0, 0usize);
    let mut offsets = zero;
    for _ in 0..shuffles {
        for (o, r) in offsets.iter_mut().zip(runs) {
            *o = (rng.next_f64() * span(r) as f64) as usize;
        }
        let (b, m) = near(runs, baseline, &offsets, radius);
        sum += b;
        sum_median += m;
        if b >= observed {
            at_least += 1;
        }
    }
    let per = |x: f64| {
        if shuffles > 0 {
            x / shuffles as f64
        } else {
            f64::NAN
        }
    };
    SpatialAlignment {
        runs: runs.len(),
        spikes: runs.iter().map(|r| r.spikes.len()).sum(),
        near_fraction: observed,
        baseline_fraction: per(sum),
        median_distance: median,
        baseline_median_distance: per(sum_median),
        p_value: (1 + at_least) as f64 / (1 + shuffles) as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat energy with bumps at the given times.
    fn bumps(at: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..800).map(|m| m as f64 * 0.1).collect();
        let e = t
            .iter()
            .map(|&ti| {
                0.001
                    + at.iter()
                        .map(|&a| 0.01 * (-(ti - a).powi(2) / 0.02).exp())
                        .sum::<f64>()
            })
            .collect();
        (t, e)
    }

    #[test]
    fn spikes_are_found_where_the_bumps_are() {
        let (t, e) = bumps(&[10.0, 30.0, 55.0]);
        let sp = spikes(&t, &e, &AlignSettings::default());
        assert_eq!(sp.len(), 3, "{sp:?}");
        for (s, want) in sp.iter().zip([10.0, 30.0, 55.0]) {
            assert!((s - want).abs() < 0.051, "{sp:?}");
        }
    }

    #[test]
    fn spikes_at_crossings_beat_the_shifted_baseline() {
        let at: Vec<f64> = (0..8).map(|k| 5.0 + 9.3 * k as f64).collect();
        let (t, e) = bumps(&at);
        let crossings: Vec<f64> = at.iter().map(|a| a + 0.2).collect();
        let s = AlignSettings::default();
        let a = alignment(&t, &e, &crossings, &s);
        assert_eq!(a.aligned_fraction, 1.0);
        assert!(a.baseline_fraction < 0.3, "{a:?}");
        assert!(a.p_value < 0.05, "{a:?}");
        // Crossings unrelated to the spikes are not significant.
        let far: Vec<f64> = at.iter().map(|a| a + 3.0).collect();
        let b = alignment(&t, &e, &far, &s);
        assert_eq!(b.aligned_fraction, 0.0);
        assert_eq!(b.p_value, 1.0);
        // Deterministic.
        assert_eq!(alignment(&t, &e, &crossings, &s), a);
    }

    #[test]
    fn spikes_on_ridges_beat_the_shifted_tracks_in_space() {
        // Tracks 800 steps long, near a ridge (distance 0.02) one step in 20, far (0.5)
        // otherwise; spikes on near steps, or on far ones. Against other frames (10 of them)
        // a spike is near in one of ten, or, where the ridges never move, always.
        let track = |k: usize| -> Vec<f64> {
            (0..800)
                .map(|m| {
                    if (m + k).is_multiple_of(20) {
                        0.02
                    } else {
                        0.5
                    }
                })
                .collect()
        };
        let on: Vec<TrackDistances> = (0..30)
            .map(|k| {
                TrackDistances {
                    distance: track(k),
                    spikes: (0..800)
                        .filter(|m| (m + k).is_multiple_of(20))
                        .step_by(8)
                        .collect(),
                    by_offset: Vec::new(),
                }
                .with_frames(10, |_, o| if o == 0 { 0.02 } else { 0.5 })
            })
            .collect();
        for baseline in [Baseline::TrackShift, Baseline::FrameShift] {
            let a = spatial_alignment(&on, baseline, 0.1, 999, 1);
            let chance = if baseline == Baseline::TrackShift {
                0.05
            } else {
                0.1
            };
            assert_eq!(a.spikes, 30 * 5);
            assert_eq!(a.near_fraction, 1.0);
            assert_eq!(a.median_distance, 0.02);
            assert!((a.baseline_fraction - chance).abs() < 0.015, "{a:?}");
            assert_eq!(a.p_value, 1.0 / 1000.0);
            assert_eq!(spatial_alignment(&on, baseline, 0.1, 999, 1), a);
        }
        let still: Vec<TrackDistances> = on
            .iter()
            .cloned()
            .map(|r| r.with_frames(10, |_, _| 0.02))
            .collect();
        assert_eq!(
            spatial_alignment(&still, Baseline::FrameShift, 0.1, 999, 1).p_value,
            1.0
        );
        let off: Vec<TrackDistances> = on
            .iter()
            .map(|r| TrackDistances {
                distance: r.distance.clone(),
                spikes: r.spikes.iter().map(|m| m + 3).collect(),
                by_offset: Vec::new(),
            })
            .collect();
        let b = spatial_alignment(&off, Baseline::TrackShift, 0.1, 999, 1);
        assert_eq!(b.near_fraction, 0.0);
        assert_eq!(b.p_value, 1.0);
    }
}
