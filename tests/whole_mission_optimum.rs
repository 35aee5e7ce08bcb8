//! The whole-mission optimum (`flowguide optimal`, `flowguide_core::optimum`): it matches an
//! independent IPOPT solve of the same problem, it is a local optimum of the closed loop's
//! own metric (checked by finite differences of the plant's rollout, not by the solver's
//! residual), no start beats it, an MPC start scores as its closed loop does, and the command
//! refuses bad input by name.

use std::process::Command;

use flowguide_core::flow::{Flow, Vec2};
use flowguide_core::mpc::MpcSettings;
use flowguide_core::optimum::{
    best, mpc_start, rollout, solve_one, LocalOptimum, OptimumSettings, Start, StartKind,
};
use flowguide_core::random::SplitMix64;
use flowguide_core::sim::Scenario;

/// `J_opt` against IPOPT's (tests/data/optimal_ipopt_30.json): within 0.1 %.
const IPOPT_REL_TOL: f64 = 1e-3;
/// Projected gradient of the rollout's `j_total` at the optimum (the solver stops at 1e-7).
const STATIONARITY_TOL: f64 = 1e-5;
/// Central-difference step on one thrust component.
const FD_STEP: f64 = 1e-6;
/// A thrust this close to its bound counts as on it.
const ACTIVE_TOL: f64 = 1e-7;
/// Thrust components checked by finite differences.
const CHECKED: usize = 40;

/// The seed's mission shortened to 30 model time units, R/Q 2 (the fixture's scenario).
fn case() -> (Flow, MpcSettings, Scenario) {
    let sc = Scenario {
        duration: 30.0,
        ..Scenario::default()
    };
    (Flow::default(), MpcSettings::default(), sc)
}

fn solve_all(flow: &Flow, s: &MpcSettings, sc: &Scenario) -> Vec<LocalOptimum> {
    let o = OptimumSettings::default();
    let mut starts = vec![Start {
        kind: StartKind::Drift,
        u: vec![[0.0; 2]; sc.steps(s.dt)],
    }];
    for h in [2.0, 4.0, 7.5] {
        starts.push(
            mpc_start(flow, s, sc, h, None, &mut |_, _| {})
                .expect("completes")
                .0,
        );
    }
    starts
        .iter()
        .map(|st| solve_one(flow, s, sc, &o, st).expect("solves"))
        .collect()
}

fn fixture_j_opt() -> f64 {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/optimal_ipopt_30.json"
    ))
    .expect("fixture");
    let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    v["j_opt"].as_f64().expect("j_opt")
}

#[test]
fn matches_ipopt_and_no_start_beats_it() {
    let (flow, s, sc) = case();
    let optima = solve_all(&flow, &s, &sc);
    let b = &optima[best(&optima).expect("a best")];
    let j_ipopt = fixture_j_opt();
    let rel = (b.metrics.j_total - j_ipopt) / j_ipopt;
    assert!(
        rel.abs() <= IPOPT_REL_TOL,
        "J_opt {} against IPOPT's {j_ipopt} ({:.2e} relative)",
        b.metrics.j_total,
        rel
    );
    for o in &optima {
        assert!(
            b.metrics.j_total <= o.start.j_total,
            "the start {:?} ({}) beats the optimum ({})",
            o.kind,
            o.start.j_total,
            b.metrics.j_total
        );
    }
}

/// `j_total` of `u` through the plant.
fn j(flow: &Flow, s: &MpcSettings, sc: &Scenario, u: &[Vec2]) -> f64 {
    rollout(flow, s, sc, u).1.j_total
}

#[test]
fn the_optimum_is_stationary_in_the_plants_own_metric() {
    let (flow, s, sc) = case();
    let optima = solve_all(&flow, &s, &sc);
    let b = &optima[best(&optima).expect("a best")];
    let mut rng = SplitMix64(7);
    let mut free = 0;
    for _ in 0..CHECKED {
        let m = (rng.next_f64() * b.u.len() as f64) as usize % b.u.len();
        let i = usize::from(rng.next_f64() < 0.5);
        let mut up = b.u.clone();
        let mut down = b.u.clone();
        up[m][i] += FD_STEP;
        down[m][i] -= FD_STEP;
        let g = (j(&flow, &s, &sc, &up) - j(&flow, &s, &sc, &down)) / (2.0 * FD_STEP);
        let u = b.u[m][i];
        if u >= s.umax - ACTIVE_TOL {
            // On the upper bound: only lowering it is feasible, and that must not lower J.
            assert!(
                g <= STATIONARITY_TOL,
                "u[{m}][{i}] = {u} on the bound, dJ/du {g}"
            );
        } else if u <= -s.umax + ACTIVE_TOL {
            assert!(
                g >= -STATIONARITY_TOL,
                "u[{m}][{i}] = {u} on the bound, dJ/du {g}"
            );
        } else {
            assert!(g.abs() <= STATIONARITY_TOL, "u[{m}][{i}] = {u}, dJ/du {g}");
            free += 1;
        }
    }
    assert!(free > 0, "no free thrust component was checked");
}

#[test]
fn an_mpc_start_scores_as_its_closed_loop() {
    let (flow, s, sc) = case();
    let (st, summary) = mpc_start(&flow, &s, &sc, 4.0, None, &mut |_, _| {}).expect("completes");
    let o = solve_one(&flow, &s, &sc, &OptimumSettings::default(), &st).expect("solves");
    assert_eq!(o.start.j_total, summary.j_total);
    assert_eq!(o.start.energy, summary.energy);
}

fn optimal(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_flowguide"))
        .arg("optimal")
        .args(args)
        .output()
        .expect("runs")
}

#[test]
fn bad_input_is_refused_by_name() {
    let dir = std::env::temp_dir().join(format!("fg-optimal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let out = dir.join("o.json");
    let o = optimal(&[
        "--duration",
        "1",
        "--start-horizons",
        "0.01",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("optimal.start_horizons"), "{err}");

    // Longer than one solve can take: refused before any work, by the flag's name.
    let o = optimal(&["--duration", "1000", "--out", out.to_str().expect("utf-8")]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--duration") && err.contains("5000"), "{err}");

    let short = dir.join("short.json");
    std::fs::write(&short, r#"{"trajectory": [{"ux": 0.0, "uy": 0.0}]}"#).expect("write");
    let o = optimal(&[
        "--duration",
        "1",
        "--start-horizons",
        "0.5",
        "--init",
        short.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("short.json") && err.contains("10 steps"),
        "{err}"
    );
    assert!(!out.exists(), "a refused run wrote its output");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_document_is_deterministic() {
    let dir = std::env::temp_dir().join(format!("fg-optimal-det-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let run = |name: &str| {
        let p = dir.join(name);
        let o = optimal(&[
            "--duration",
            "10",
            "--start-horizons",
            "2,4",
            "--no-timing",
            "--out",
            p.to_str().expect("utf-8"),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(p).expect("read")
    };
    let (a, b) = (run("a.json"), run("b.json"));
    assert_eq!(a, b);
    let v: serde_json::Value = serde_json::from_slice(&a).expect("JSON");
    assert_eq!(v["starts"].as_array().expect("starts").len(), 3);
    assert_eq!(v["trajectory"].as_array().expect("trajectory").len(), 100);
    std::fs::remove_dir_all(&dir).ok();
}
