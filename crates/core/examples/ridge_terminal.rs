//! The seed's suggestion tried: ridges of the FTLE field as planning features, as the terminal
//! cost of a short horizon (T_H = 2), against plain T_H = 2 and the value table
//! (docs/cost-to-go.md, "FTLE ridges as planning features").
//!
//! Each feature is a table over `(x, y, phase)` on the value table's grid (64 cells, one margin
//! cell, 100 phases of the gyre's period), read by the SQP as `h(x_N, p(t_N))` with the
//! bicubic interpolant's exact derivatives, like the value function:
//!
//! ```text
//! attract:  h = -w lambda_b(x, t),   lambda_b = sigma(x, t; -T) T   (attracting LCS: a reward)
//! repel:    h = +w lambda_f(x, t),   lambda_f = sigma(x, t; +T) T   (repelling LCS: a penalty)
//! side:     h = w Q |phi_T(x, t) - g|^2                            (where the drift carries x)
//! ```
//!
//! `lambda = sigma |T|` is the logarithm of the largest stretching over `T` (dimensionless),
//! `w` in the cost's units. `side` is the flow map the FTLE differentiates: it jumps across a
//! repelling ridge, so it says on which side of the ridge the horizon ends. Weights and FTLE
//! times are chosen on two tuning missions (below), then reported on the seed's mission and on
//! the untuned case of docs/cost-to-go.md.
//!
//! Run: `cargo run --release -p flowguide-core --example ridge_terminal`.

use std::sync::Arc;

use rayon::prelude::*;

use flowguide_core::flow::{Flow, Vec2};
use flowguide_core::lcs::ftle::{flow_map, ftle, Grid, DEFAULT_STEP};
use flowguide_core::mpc::terminal::{build, ValueGrid, ValueStats, ValueTable};
use flowguide_core::mpc::{MpcSettings, NoClock, TerminalKind, ValueKey};
use flowguide_core::sim::{simulate, simulate_with, Scenario};

/// The short horizon the feature should make fly like a long one.
const HORIZON: f64 = 2.0;
/// FTLE integration times tried (model time).
const FTLE_TIMES: [f64; 3] = [2.0, 5.0, 10.0];
/// Weights tried for `attract` and `repel` (cost units per unit of ln-stretch).
const STRETCH_WEIGHTS: [f64; 5] = [0.03, 0.1, 0.3, 1.0, 3.0];
/// Weights tried for `side` (multiples of `Q`).
const SIDE_WEIGHTS: [f64; 5] = [0.3, 1.0, 3.0, 10.0, 30.0];
/// The R/Q of the tuning runs.
const TUNING_RQ: [f64; 3] = [2.0, 10.0, 50.0];
/// The tuning missions: (start, goal), 80 time units; neither is reported.
const TUNING: [(Vec2, Vec2); 2] = [([0.2, 0.9], [1.5, 0.5]), ([1.0, 0.1], [0.4, 0.7])];
/// The seed's R/Q grid of docs/cost-to-go.md with `flowguide optimal`'s J_opt there.
const SEED_RQ: [(f64, f64); 10] = [
    (1.0, 7.263),
    (2.0, 7.853),
    (3.0, 8.361),
    (5.0, 9.194),
    (10.0, 10.428),
    (20.0, 11.602),
    (30.0, 12.252),
    (50.0, 13.035),
    (70.0, 13.532),
    (100.0, 14.047),
];
/// The untuned case of docs/cost-to-go.md, with its J_opt at R/Q 3 and 30.
const UNTUNED: (Vec2, Vec2, [(f64, f64); 2]) =
    ([1.6, 0.2], [1.4, 0.6], [(3.0, 2.9787), (30.0, 5.3825)]);

#[derive(Debug, Clone, Copy, PartialEq)]
enum Feature {
    Attract,
    Repel,
    Side,
}

#[derive(Debug, Clone, Copy)]
struct Variant {
    feature: Feature,
    ftle_time: f64,
    weight: f64,
}

impl std::fmt::Display for Variant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:?} T {} w {}",
            self.feature, self.ftle_time, self.weight
        )
    }
}

/// The raw fields of one FTLE time on the table's grid, phase by phase: ln-stretch forward and
/// backward, and the drifters' end points.
struct Fields {
    forward: Vec<f64>,
    backward: Vec<f64>,
    end: Vec<Vec2>,
}

fn drifter_grid(g: &ValueGrid) -> Grid {
    Grid {
        x_min: g.x0,
        x_max: g.x0 + (g.nx - 1) as f64 * g.h,
        nx: g.nx,
        y_min: g.y0,
        y_max: g.y0 + (g.ny - 1) as f64 * g.h,
        ny: g.ny,
    }
}

fn fields(flow: &Flow, g: &ValueGrid, dt: f64, time: f64) -> Fields {
    let grid = drifter_grid(g);
    let mut out = Fields {
        forward: Vec::with_capacity(g.len()),
        backward: Vec::with_capacity(g.len()),
        end: Vec::with_capacity(g.len()),
    };
    for p in 0..g.phases {
        let t = p as f64 * dt;
        let f = ftle(flow, &grid, t, time, DEFAULT_STEP);
        let b = ftle(flow, &grid, t, -time, DEFAULT_STEP);
        let m = flow_map(flow, &grid, t, time, DEFAULT_STEP);
        out.forward.extend(f.sigma.iter().map(|s| s * time));
        out.backward.extend(b.sigma.iter().map(|s| s * time));
        out.end.extend(m.x.iter().zip(&m.y).map(|(x, y)| [*x, *y]));
    }
    out
}

fn feature_table(key: ValueKey, g: ValueGrid, f: &Fields, v: Variant) -> Arc<ValueTable> {
    let goal = key.goal;
    let q = key.q;
    let values: Vec<f64> = match v.feature {
        Feature::Attract => f.backward.iter().map(|l| -v.weight * l).collect(),
        Feature::Repel => f.forward.iter().map(|l| v.weight * l).collect(),
        Feature::Side => f
            .end
            .iter()
            .map(|e| {
                let d = [e[0] - goal[0], e[1] - goal[1]];
                v.weight * q * (d[0] * d[0] + d[1] * d[1])
            })
            .collect(),
    };
    let energy = vec![0.0; values.len()];
    let stats = ValueStats {
        periods: 0,
        change: 0.0,
        rho: 0.0,
        energy_rate: 0.0,
    };
    Arc::new(ValueTable::from_parts(key, g, values, energy, stats).expect("feature table"))
}

fn settings(horizon: f64, rq: f64) -> MpcSettings {
    let mut s = MpcSettings {
        horizon,
        r_over_q: rq,
        ..Default::default()
    };
    s.terminal.kind = TerminalKind::Value;
    s
}

fn scenario(start: Vec2, goal: Vec2) -> Scenario {
    Scenario {
        start,
        goal,
        ..Default::default()
    }
}

/// The closed loop's `j_total` at T_H 2, with the table as the terminal cost or without.
fn j_with(flow: &Flow, rq: f64, sc: &Scenario, table: Option<Arc<ValueTable>>) -> f64 {
    j_at(flow, HORIZON, rq, sc, table)
}

fn j_at(flow: &Flow, horizon: f64, rq: f64, sc: &Scenario, table: Option<Arc<ValueTable>>) -> f64 {
    let run = match table {
        Some(t) => simulate_with(
            flow,
            None::<&Flow>,
            &settings(horizon, rq),
            sc,
            Some(t),
            &NoClock,
            false,
            &mut |_, _| {},
        ),
        None => {
            let s = MpcSettings {
                horizon,
                r_over_q: rq,
                ..Default::default()
            };
            simulate(flow, &s, sc, &NoClock, false, &mut |_, _| {})
        }
    };
    run.summary.j_total
}

fn variants() -> Vec<Variant> {
    let mut out = Vec::new();
    for &ftle_time in &FTLE_TIMES {
        for (feature, weights) in [
            (Feature::Attract, STRETCH_WEIGHTS),
            (Feature::Repel, STRETCH_WEIGHTS),
            (Feature::Side, SIDE_WEIGHTS),
        ] {
            for weight in weights {
                out.push(Variant {
                    feature,
                    ftle_time,
                    weight,
                });
            }
        }
    }
    out
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    let flow = Flow::default();
    let s = settings(HORIZON, 1.0);
    let g = ValueGrid::of(&ValueKey::new(&flow, &s, [0.0, 0.0])).expect("grid");
    let all: Vec<(f64, Fields)> = FTLE_TIMES
        .iter()
        .map(|&t| (t, fields(&flow, &g, s.dt, t)))
        .collect();
    let fields_of = |t: f64| &all.iter().find(|(ft, _)| *ft == t).unwrap().1;
    let table = |v: Variant, rq: f64, goal: Vec2| {
        feature_table(
            ValueKey::new(&flow, &settings(HORIZON, rq), goal),
            g,
            fields_of(v.ftle_time),
            v,
        )
    };

    // Tuning: the median over the tuning runs of J / J_plain.
    let tuning_runs: Vec<(Vec2, Vec2, f64)> = TUNING
        .iter()
        .flat_map(|&(a, b)| TUNING_RQ.iter().map(move |&rq| (a, b, rq)))
        .collect();
    let plain: Vec<f64> = tuning_runs
        .par_iter()
        .map(|&(a, b, rq)| j_with(&flow, rq, &scenario(a, b), None))
        .collect();
    println!(
        "## Tuning (missions {TUNING:?}, R/Q {TUNING_RQ:?}): median J / J_plain at T_H {HORIZON}\n"
    );
    println!("plain J: {plain:?}\n");
    let vs = variants();
    let scores: Vec<(Variant, f64, Vec<f64>)> = vs
        .par_iter()
        .map(|&v| {
            let ratios: Vec<f64> = tuning_runs
                .iter()
                .zip(&plain)
                .map(|(&(a, b, rq), jp)| {
                    j_with(&flow, rq, &scenario(a, b), Some(table(v, rq, b))) / jp
                })
                .collect();
            (v, median(ratios.clone()), ratios)
        })
        .collect();
    println!("| variant | median | ratios |\n|---|---|---|");
    for (v, m, r) in &scores {
        let r: Vec<String> = r.iter().map(|x| format!("{x:.3}")).collect();
        println!("| {v} | {m:.3} | {} |", r.join(" "));
    }
    let best: Vec<Variant> = [Feature::Attract, Feature::Repel, Feature::Side]
        .iter()
        .map(|&f| {
            scores
                .iter()
                .filter(|(v, _, _)| v.feature == f)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap()
                .0
        })
        .collect();
    println!();
    for v in &best {
        println!("best {:?}: {v}", v.feature);
    }

    // Reported: the seed's mission and the untuned case, each feature at its tuned setting.
    let seed = scenario([2.0, 1.0], [0.5, 0.5]);
    let untuned = scenario(UNTUNED.0, UNTUNED.1);
    let mut cases: Vec<(&str, Scenario, f64, f64)> = SEED_RQ
        .iter()
        .map(|&(rq, j)| ("seed", seed.clone(), rq, j))
        .collect();
    cases.extend(
        UNTUNED
            .2
            .iter()
            .map(|&(rq, j)| ("untuned", untuned.clone(), rq, j)),
    );
    let rows: Vec<String> = cases
        .par_iter()
        .map(|(name, sc, rq, j_opt)| {
            let plain = j_with(&flow, *rq, sc, None);
            let key = ValueKey::new(&flow, &settings(HORIZON, *rq), sc.goal);
            let value = j_with(
                &flow,
                *rq,
                sc,
                Some(Arc::new(build(key, &mut |_, _| {}).expect("value table"))),
            );
            let feats: Vec<String> = best
                .iter()
                .map(|&v| {
                    let j = j_with(&flow, *rq, sc, Some(table(v, *rq, sc.goal)));
                    format!("{j:.3} ({:.3}x, {:.3}x)", j / j_opt, j / plain)
                })
                .collect();
            format!(
                "| {name} | {rq} | {j_opt} | {plain:.3} ({:.3}x) | {value:.3} ({:.3}x) | {} |",
                plain / j_opt,
                value / j_opt,
                feats.join(" | ")
            )
        })
        .collect();
    println!("\n## Reported: J (J / J_opt, J / J_plain) at T_H {HORIZON}\n");
    let heads: Vec<String> = best.iter().map(|v| v.to_string()).collect();
    println!(
        "| case | R/Q | J_opt | plain | value | {} |\n|---|---|---|---|---|{}",
        heads.join(" | "),
        "---|".repeat(best.len())
    );
    for r in rows {
        println!("{r}");
    }

    // The seed's loop (T_H 4, R/Q 2: a full turn of the right gyre, which the seed ascribes to
    // ending on the wrong side of a repelling LCS): does a feature remove it?
    println!("\n## The loop of T_H 4, R/Q 2 (seed's mission; J_opt 7.853)\n");
    println!("| terminal | J |\n|---|---|");
    println!("| none | {:.3} |", j_at(&flow, 4.0, 2.0, &seed, None));
    for &v in &best {
        println!(
            "| {v} | {:.3} |",
            j_at(&flow, 4.0, 2.0, &seed, Some(table(v, 2.0, seed.goal)))
        );
    }
}
