//! Closed-loop costs against an independent reference: the same discretization solved by
//! CasADi + IPOPT (`scripts/mpc_ipopt.py`), whose `j_total` per case is recorded in
//! `tests/data/ipopt_reference.json` by `scripts/bench-mpc --fixture`.

use flowguide_config::Config;
use flowguide_core::mpc::NoClock;
use flowguide_core::sim::simulate;

/// Relative `j_total` difference allowed against IPOPT, either way (the 1%): a cost
/// much below IPOPT's would be as suspect as one above (a different problem solved, or a
/// constraint dropped). A NaN fails it.
const J_TOTAL_REL_TOL: f64 = 0.01;

#[test]
fn closed_loop_cost_matches_ipopt() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ipopt_reference.json");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert!(cases.len() >= 10);
    for c in cases {
        let mut cfg = Config::default();
        cfg.mpc.horizon = c["horizon"].as_f64().unwrap();
        cfg.mpc.r_over_q = c["r_over_q"].as_f64().unwrap();
        cfg.scenario.duration = c["duration"].as_f64().unwrap();
        cfg.validate().unwrap();
        let ours = simulate(
            cfg.flow.model().unwrap(),
            &cfg.mpc,
            &cfg.scenario,
            &NoClock,
            false,
            &mut |_, _| {},
        )
        .summary
        .j_total;
        let reference = c["j_total_ipopt"].as_f64().unwrap();
        assert!(reference > 0.0, "IPOPT's j_total {reference} is not a cost");
        let rel = (ours - reference) / reference;
        eprintln!(
            "T_H {} R/Q {}: ours {ours:.6} ipopt {reference:.6} ({:+.4}%)",
            cfg.mpc.horizon,
            cfg.mpc.r_over_q,
            rel * 100.0
        );
        assert!(
            rel.abs() <= J_TOTAL_REL_TOL,
            "T_H {} R/Q {}: {ours} vs IPOPT {reference} ({:+.4}%, allowed ±{}%)",
            cfg.mpc.horizon,
            cfg.mpc.r_over_q,
            rel * 100.0,
            J_TOTAL_REL_TOL * 100.0
        );
    }
}
