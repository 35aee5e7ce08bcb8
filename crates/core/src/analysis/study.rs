//! A sweep's rows read as the seed's study: Pareto fronts with their break points, bifurcations
//! along R/Q and along T_H, how close each horizon comes to the best one, and to the front of
//! all horizons.
//!
//! Rows are grouped by every swept value except the one varied: fronts and R/Q bifurcations
//! group by all but `mpc.r_over_q`, T_H bifurcations by all but `mpc.horizon`. The horizon
//! comparisons group by all but both: the cost ratio compares horizons at equal R/Q, the
//! nearness ([`super::pareto::distance_to_front`]) puts each run against the front pooled over
//! the group's horizons (the seed's "short horizons are often nearly optimal", read on its
//! Fig. 7), and the knee trend ranks the knees' depths against T_H (Spearman). Rows with an
//! error are left out (and counted).
//!
//! Which sums are the axes (and the cost that jumps) is the [`Convention`]'s, and so are the
//! axes the knee is found on.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::bifurcation::{bifurcations, Bifurcation, JumpSettings, SeqPoint};
use super::median;
use super::pareto::{against_shuffles, distance_to_front, front, knee, FrontNull, KneeAxes, Point};
use super::row::{ParamValue, Row};
use crate::metrics::Magnitudes;
use crate::sim::Summary;

pub const R_OVER_Q: &str = "mpc.r_over_q";
pub const HORIZON: &str = "mpc.horizon";

/// The swept values of a row other than those in `except`, as a group key.
fn key(row: &Row, except: &[&str]) -> BTreeMap<String, ParamValue> {
    row.params
        .iter()
        .filter(|(k, _)| !except.contains(&k.as_str()))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect()
}

/// A group key as text, `{"name":value,...}` in name order: groups are listed in its order.
fn group_text(k: &BTreeMap<String, ParamValue>) -> String {
    let fields: Vec<String> = k.iter().map(|(n, v)| format!("{n:?}:{v}")).collect();
    format!("{{{}}}", fields.join(","))
}

/// The sums a study reads from each run's summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Convention {
    /// The seed's captions and our default: `sum |x - g|^2 dt`, `sum |u|^2 dt`, `j_total`;
    /// knees on log energy.
    Squared,
    /// The seed's code (its sweep scripts and Fig. 7 axes): `sum |x - g| dt`, `sum |u| dt`
    /// and `Q sum |x - g| dt + R sum |u| dt` ([`Summary::authors`]); knees on linear axes.
    Authors,
}

impl Convention {
    /// A run's costs in this convention.
    pub fn costs(self, s: &Summary) -> Magnitudes {
        match self {
            Convention::Squared => Magnitudes {
                j_total: s.j_total,
                j_state: s.j_state,
                j_control: s.j_control,
                state_error: s.state_error,
                energy: s.energy,
            },
            Convention::Authors => s.authors,
        }
    }

    /// The axes its knees are found on (those its figures draw).
    pub fn knee_axes(self) -> KneeAxes {
        match self {
            Convention::Squared => KneeAxes::LogEnergy,
            Convention::Authors => KneeAxes::Linear,
        }
    }

    /// The state-error and energy axes' labels.
    pub fn axis_labels(self) -> (&'static str, &'static str) {
        match self {
            Convention::Squared => ("state error  sum |x - g|^2 dt", "energy  sum |u|^2 dt"),
            Convention::Authors => ("state error  sum |x - g| dt", "energy  sum |u| dt"),
        }
    }
}

impl std::str::FromStr for Convention {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::validate::variant_from_str(s)
    }
}

/// The Pareto front of one group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Front {
    /// The group's other swept values.
    pub group: BTreeMap<String, ParamValue>,
    pub points: usize,
    /// Front points by increasing state error, with the R/Q of each.
    pub front: Vec<FrontPoint>,
    /// The break point, if the front has one.
    pub knee: Option<FrontPoint>,
    /// Its depth below the front's chord (see [`super::pareto`]).
    pub knee_depth: Option<f64>,
    /// The front's size and knee depth against random pairings of the same state errors and
    /// energies ([`against_shuffles`], [`NULL_DRAWS`] draws, seed [`NULL_SEED`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub null: Option<FrontNull>,
}

/// Random pairings per front in its null test: enough that the smallest p-value,
/// `1 / (1 + NULL_DRAWS)`, survives a Holm correction over a hundred tests.
pub const NULL_DRAWS: usize = 19_999;
/// The null test's seed (the same for every front: the result is a function of the points).
pub const NULL_SEED: u64 = 1;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrontPoint {
    pub r_over_q: f64,
    pub state_error: f64,
    pub energy: f64,
    pub index: usize,
}

/// Bifurcations along one parameter within one group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Along {
    pub group: BTreeMap<String, ParamValue>,
    pub varied: String,
    pub bifurcations: Vec<Bifurcation>,
}

/// How one horizon compares with the best horizon at the same other values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HorizonScore {
    pub group: BTreeMap<String, ParamValue>,
    pub horizon: f64,
    /// Median over the group's R/Q values of `j_total(T_H) / min over T_H of j_total`.
    pub median_ratio_to_best: f64,
    /// Fraction of R/Q values at which this horizon is within 5% of the best.
    pub within_5_percent: f64,
}

/// How near one horizon's runs come to the front pooled over the group's horizons.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NearFront {
    pub group: BTreeMap<String, ParamValue>,
    pub horizon: f64,
    pub runs: usize,
    /// Median over the runs of their distance to the pooled front.
    pub median_distance: f64,
    /// Fractions of the runs within 5% and 10% of it.
    pub within_5_percent: f64,
    pub within_10_percent: f64,
    /// Median distance over the runs with R/Q < 1 and with R/Q > 10 (NaN if none).
    pub median_distance_below_1: f64,
    pub median_distance_above_10: f64,
}

/// The knees' depths against the horizon within one group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KneeTrend {
    pub group: BTreeMap<String, ParamValue>,
    /// `(T_H, depth)` of each front with a knee, by horizon (a front without one: depth 0).
    pub depths: Vec<(f64, f64)>,
    /// Spearman rank correlation of depth against T_H (negative: deeper for short horizons).
    pub spearman: f64,
}

/// Everything `flowguide analyze` says about a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Study {
    pub convention: Convention,
    pub rows: usize,
    pub failed: usize,
    pub fronts: Vec<Front>,
    pub along_r_over_q: Vec<Along>,
    pub along_horizon: Vec<Along>,
    pub horizons: Vec<HorizonScore>,
    pub near_front: Vec<NearFront>,
    pub knee_trend: Vec<KneeTrend>,
}

type Group<'a> = BTreeMap<String, Vec<&'a Row>>;

/// Rows with a number for `except[0]`, grouped by their other swept values.
fn groups<'a>(
    rows: &[&'a Row],
    except: &[&str],
) -> Vec<(BTreeMap<String, ParamValue>, Vec<&'a Row>)> {
    let mut g: Group = BTreeMap::new();
    let mut keys: BTreeMap<String, BTreeMap<String, ParamValue>> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.param(except[0]).is_some()) {
        let k = key(r, except);
        let s = group_text(&k);
        keys.entry(s.clone()).or_insert(k);
        g.entry(s).or_default().push(r);
    }
    g.into_iter()
        .map(|(s, v)| (keys.remove(&s).unwrap_or_default(), v))
        .collect()
}

fn along(rows: &[&Row], varied: &str, c: Convention, s: &JumpSettings) -> Vec<Along> {
    groups(rows, &[varied])
        .into_iter()
        .map(|(group, members)| {
            let seq: Vec<SeqPoint> = members
                .iter()
                .filter_map(|r| {
                    Some(SeqPoint {
                        param: r.param(varied)?,
                        j_total: c.costs(r.summary.as_ref()?).j_total,
                        class: r.features.as_ref()?.approach.class.clone(),
                    })
                })
                .collect();
            Along {
                group,
                varied: varied.to_string(),
                bifurcations: bifurcations(&seq, s),
            }
        })
        .collect()
}

/// `(state error, energy)` of each row with a summary, `id` = its position in `rows`.
pub fn points_of(rows: &[&Row], convention: Convention) -> Vec<Point> {
    rows.iter()
        .enumerate()
        .filter_map(|(i, r)| {
            let c = convention.costs(r.summary.as_ref()?);
            Some(Point {
                state_error: c.state_error,
                energy: c.energy,
                id: i,
            })
        })
        .collect()
}

/// Spearman rank correlation (ties get their mean rank); NaN below 3 pairs or with no spread.
pub fn spearman(pairs: &[(f64, f64)]) -> f64 {
    fn ranks(v: &[f64]) -> Vec<f64> {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        let mut r = vec![0.0; v.len()];
        let mut i = 0;
        while i < idx.len() {
            let mut j = i;
            while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
                j += 1;
            }
            for &k in &idx[i..=j] {
                r[k] = 0.5 * (i + j) as f64;
            }
            i = j + 1;
        }
        r
    }
    if pairs.len() < 3 {
        return f64::NAN;
    }
    let rx = ranks(&pairs.iter().map(|p| p.0).collect::<Vec<_>>());
    let ry = ranks(&pairs.iter().map(|p| p.1).collect::<Vec<_>>());
    let n = rx.len() as f64;
    let (mx, my) = (rx.iter().sum::<f64>() / n, ry.iter().sum::<f64>() / n);
    let cov: f64 = rx.iter().zip(&ry).map(|(a, b)| (a - mx) * (b - my)).sum();
    let vx: f64 = rx.iter().map(|a| (a - mx).powi(2)).sum();
    let vy: f64 = ry.iter().map(|b| (b - my).powi(2)).sum();
    cov / (vx * vy).sqrt()
}

/// Each horizon's runs against the front pooled over the group's horizons.
fn near_front(ok: &[&Row], c: Convention) -> Vec<NearFront> {
    let mut out = Vec::new();
    for (group, members) in groups(ok, &[HORIZON, R_OVER_Q]) {
        let pts = points_of(&members, c);
        let pooled = front(&pts);
        let mut by_h: BTreeMap<u64, Vec<(f64, f64)>> = BTreeMap::new();
        for p in &pts {
            let r = members[p.id];
            let (Some(h), q) = (r.param(HORIZON), r.param(R_OVER_Q).unwrap_or(f64::NAN)) else {
                continue;
            };
            by_h.entry(h.to_bits())
                .or_default()
                .push((q, distance_to_front(p, &pooled)));
        }
        for (h, d) in by_h {
            let all: Vec<f64> = d.iter().map(|x| x.1).collect();
            let within = |e: f64| all.iter().filter(|&&x| x <= e).count() as f64 / all.len() as f64;
            let sel = |f: &dyn Fn(f64) -> bool| {
                median(&d.iter().filter(|x| f(x.0)).map(|x| x.1).collect::<Vec<_>>())
            };
            out.push(NearFront {
                group: group.clone(),
                horizon: f64::from_bits(h),
                runs: all.len(),
                median_distance: median(&all),
                within_5_percent: within(0.05),
                within_10_percent: within(0.10),
                median_distance_below_1: sel(&|q| q < 1.0),
                median_distance_above_10: sel(&|q| q > 10.0),
            });
        }
    }
    out
}

/// The knees' depths against T_H, per group of the fronts' other values.
fn knee_trend(fronts: &[Front]) -> Vec<KneeTrend> {
    type Trend = (BTreeMap<String, ParamValue>, Vec<(f64, f64)>);
    let mut by: BTreeMap<String, Trend> = BTreeMap::new();
    for f in fronts {
        let Some(h) = f.group.get(HORIZON).and_then(ParamValue::as_f64) else {
            continue;
        };
        let mut g = f.group.clone();
        g.remove(HORIZON);
        by.entry(group_text(&g))
            .or_insert_with(|| (g, Vec::new()))
            .1
            .push((h, f.knee_depth.unwrap_or(0.0)));
    }
    by.into_values()
        .map(|(group, mut depths)| {
            depths.sort_by(|a, b| a.0.total_cmp(&b.0));
            KneeTrend {
                group,
                spearman: spearman(&depths),
                depths,
            }
        })
        .collect()
}

/// The study of `rows` in `convention`.
pub fn study(rows: &[Row], convention: Convention) -> Study {
    let c = convention;
    let ok: Vec<&Row> = rows.iter().filter(|r| r.summary.is_some()).collect();
    let fronts: Vec<Front> = groups(&ok, &[R_OVER_Q])
        .into_iter()
        .map(|(group, members)| {
            let pts = points_of(&members, c);
            let f = front(&pts);
            let k = knee(&f, c.knee_axes());
            let null = against_shuffles(&pts, c.knee_axes(), NULL_DRAWS, NULL_SEED);
            let fp = |p: &Point| FrontPoint {
                r_over_q: members[p.id].param(R_OVER_Q).unwrap_or(f64::NAN),
                state_error: p.state_error,
                energy: p.energy,
                index: members[p.id].index,
            };
            Front {
                group,
                points: members.len(),
                knee: k.map(|(i, _)| fp(&f[i])),
                knee_depth: k.map(|(_, d)| d),
                front: f.iter().map(fp).collect(),
                null,
            }
        })
        .collect();
    let js = JumpSettings::default();
    let mut horizons = Vec::new();
    for (group, members) in groups(&ok, &[HORIZON, R_OVER_Q]) {
        // Within the group, best j_total per R/Q (or per nothing, if R/Q is not swept).
        let rq = |r: &Row| r.param(R_OVER_Q).map(f64::to_bits).unwrap_or(0);
        let mut best: BTreeMap<u64, f64> = BTreeMap::new();
        for r in &members {
            let j = c.costs(r.summary.as_ref().expect("filtered")).j_total;
            let b = best.entry(rq(r)).or_insert(f64::INFINITY);
            *b = b.min(j);
        }
        let mut by_h: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
        for r in &members {
            let j = c.costs(r.summary.as_ref().expect("filtered")).j_total;
            let h = r.param(HORIZON).expect("grouped on it");
            by_h.entry(h.to_bits()).or_default().push(j / best[&rq(r)]);
        }
        let mut scores: Vec<HorizonScore> = by_h
            .into_iter()
            .map(|(h, ratios)| HorizonScore {
                group: group.clone(),
                horizon: f64::from_bits(h),
                median_ratio_to_best: crate::sim::Spread::of(&ratios).median,
                within_5_percent: ratios.iter().filter(|&&x| x <= 1.05).count() as f64
                    / ratios.len() as f64,
            })
            .collect();
        scores.sort_by(|a, b| a.horizon.total_cmp(&b.horizon));
        horizons.extend(scores);
    }
    Study {
        convention,
        rows: rows.len(),
        failed: rows.len() - ok.len(),
        knee_trend: knee_trend(&fronts),
        fronts,
        along_r_over_q: along(&ok, R_OVER_Q, c, &js),
        along_horizon: along(&ok, HORIZON, c, &js),
        horizons,
        near_front: near_front(&ok, c),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_ranks_monotone_reversed_and_tied_data() {
        let up: Vec<(f64, f64)> = (0..6).map(|k| (k as f64, (k as f64).exp())).collect();
        assert!((spearman(&up) - 1.0).abs() < 1e-12);
        let down: Vec<(f64, f64)> = up.iter().map(|&(x, y)| (x, -y)).collect();
        assert!((spearman(&down) + 1.0).abs() < 1e-12);
        // Ranks of y: [1.5, 1.5, 0, 3] (ties share 1.5) against x ranks [0, 1, 2, 3].
        let tied = [(0.0, 2.0), (1.0, 2.0), (2.0, 1.0), (3.0, 5.0)];
        let r = spearman(&tied);
        let (rx, ry) = ([0.0, 1.0, 2.0, 3.0], [1.5, 1.5, 0.0, 3.0]);
        let (mx, my) = (1.5, 1.5);
        let cov: f64 = (0..4).map(|i| (rx[i] - mx) * (ry[i] - my)).sum();
        let vx: f64 = rx.iter().map(|a| (a - mx) * (a - mx)).sum();
        let vy: f64 = ry.iter().map(|b| (b - my) * (b - my)).sum();
        assert!((r - cov / (vx * vy).sqrt()).abs() < 1e-12, "{r}");
        assert!(spearman(&tied[..2]).is_nan());
    }
}
