//! A failed solve never panics and never yields a non-finite control: the controller falls
//! back to the previous plan shifted by one step and says why, as a value; a run with
//! fallbacks records and serialises them.

mod common;

use common::cli::{flowguide, ok, s};
use flowguide_core::flow::{Domain, DoubleGyre, FlowField, Hess2, Mat2, Vec2};
use flowguide_core::mpc::{
    Controller, FallbackReason, MpcSettings, NoClock, PlanStatus, QpError, QpFailure, QpSettings,
    SolveFailure, Substitute,
};
use flowguide_core::sim::{simulate, Scenario, StepRecord, StepStatus};

/// The double gyre, but NaN from `t_bad` on (a broken current forecast).
struct BrokenAfter {
    inner: DoubleGyre,
    t_bad: f64,
}

impl BrokenAfter {
    fn nan_if(&self, t: f64, v: f64) -> f64 {
        if t >= self.t_bad {
            f64::NAN
        } else {
            v
        }
    }
}

impl FlowField for BrokenAfter {
    fn velocity(&self, p: Vec2, t: f64) -> Vec2 {
        let v = self.inner.velocity(p, t);
        [self.nan_if(t, v[0]), v[1]]
    }
    fn velocity_jacobian(&self, p: Vec2, t: f64) -> (Vec2, Mat2) {
        let (v, j) = self.inner.velocity_jacobian(p, t);
        ([self.nan_if(t, v[0]), v[1]], j)
    }
    fn velocity_jacobian_hessian(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2) {
        let (v, j, h) = self.inner.velocity_jacobian_hessian(p, t);
        ([self.nan_if(t, v[0]), v[1]], j, h)
    }
    fn domain(&self) -> Domain {
        self.inner.domain()
    }
    fn max_speed(&self) -> f64 {
        self.inner.max_speed()
    }
}

fn finite(u: Vec2) -> bool {
    u[0].is_finite() && u[1].is_finite()
}

fn fallback(failure: SolveFailure, substitute: Substitute) -> PlanStatus {
    PlanStatus::Fallback(FallbackReason {
        failure,
        substitute,
    })
}

/// Every QP goes to Clarabel, which is allowed one interior-point iteration: too few.
fn starved_qp() -> MpcSettings {
    MpcSettings {
        qp_shortcut: false,
        qp: QpSettings {
            max_iter: 1,
            ..QpSettings::default()
        },
        ..MpcSettings::default()
    }
}

#[test]
fn non_finite_model_falls_back_to_the_shifted_plan() {
    let s = MpcSettings::default();
    let flow = BrokenAfter {
        inner: DoubleGyre::default(),
        t_bad: 9.05,
    };
    let mut ctl = Controller::new(&s, [0.5, 0.5]);
    // From t = 5 the horizon (4) ends at 9.0, short of t_bad.
    let good = ctl.plan(&flow, [1.5, 0.7], 5.0, &NoClock);
    assert_eq!(good.status, PlanStatus::Converged);
    // One step later it ends at 9.1, inside the broken forecast.
    let bad = ctl.plan(&flow, [1.5, 0.7], 5.0 + s.dt, &NoClock);
    assert_eq!(
        bad.status,
        fallback(SolveFailure::NonFiniteModel, Substitute::ShiftedPlan)
    );
    assert_eq!(bad.first_control(), good.u[1], "the shifted previous plan");
    assert!(bad.u.iter().all(|&u| finite(u)));
}

#[test]
fn non_finite_state_falls_back_and_recovers() {
    let s = MpcSettings::default();
    let flow = DoubleGyre::default();
    let mut ctl = Controller::new(&s, [0.5, 0.5]);
    let first = ctl.plan(&flow, [1.0, 0.5], 0.0, &NoClock);
    let bad = ctl.plan(&flow, [f64::NAN, 0.5], 0.1, &NoClock);
    assert_eq!(
        bad.status,
        fallback(SolveFailure::NonFiniteMeasurement, Substitute::ShiftedPlan)
    );
    assert_eq!(bad.first_control(), first.u[1]);
    let again = ctl.plan(&flow, [1.0, 0.5], 0.2, &NoClock);
    assert_eq!(again.status, PlanStatus::Converged);
}

#[test]
fn failure_without_a_previous_plan_means_zero_thrust() {
    let s = MpcSettings::default();
    let flow = DoubleGyre::default();
    let mut ctl = Controller::new(&s, [0.5, 0.5]);
    let zero_thrust = fallback(SolveFailure::NonFiniteMeasurement, Substitute::ZeroThrust);
    let p = ctl.plan(&flow, [0.3, f64::INFINITY], 0.0, &NoClock);
    assert_eq!(p.status, zero_thrust);
    assert_eq!(p.first_control(), [0.0, 0.0]);
    let p = ctl.plan(&flow, [0.3, 0.2], f64::NAN, &NoClock);
    assert_eq!(p.status, zero_thrust);
    assert_eq!(p.first_control(), [0.0, 0.0]);
}

#[test]
fn a_failed_qp_names_clarabels_status() {
    let s = starved_qp();
    s.validate().unwrap();
    let mut ctl = Controller::new(&s, [0.5, 0.5]);
    let p = ctl.plan(&DoubleGyre::default(), [1.5, 0.8], 0.0, &NoClock);
    let failure = SolveFailure::Qp(QpError::NotSolved(QpFailure::MaxIterations));
    assert_eq!(p.status, fallback(failure, Substitute::ZeroThrust));
    assert_eq!(p.first_control(), [0.0, 0.0]);
}

#[test]
fn a_fallback_status_serialises_tagged_and_reads_back() {
    let status = fallback(
        SolveFailure::Qp(QpError::NotSolved(QpFailure::NumericalError)),
        Substitute::ShiftedPlan,
    );
    let v = serde_json::to_value(&status).unwrap();
    assert_eq!(v["kind"], "fallback");
    assert_eq!(v["reason"]["substitute"], "shifted_plan");
    let back: PlanStatus = serde_json::from_value(v).unwrap();
    assert_eq!(back, status);
}

#[test]
fn a_run_of_fallbacks_is_recorded_and_serialises() {
    let s = starved_qp();
    let sc = Scenario {
        duration: 1.0,
        ..Scenario::default()
    };
    let run = simulate(
        &DoubleGyre::default(),
        &s,
        &sc,
        &NoClock,
        false,
        &mut |_, _| {},
    );
    assert_eq!(run.summary.fallbacks, run.summary.steps);
    assert!(run.records.iter().all(|r| r.status == StepStatus::Fallback));
    let json = serde_json::to_string(&run.records).unwrap();
    assert!(json.contains(r#""status":"fallback""#), "{json}");
    let back: Vec<StepRecord> = serde_json::from_str(&json).unwrap();
    assert_eq!(back, run.records);
}

#[test]
fn the_cli_writes_fallback_steps_into_json_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("starved.toml");
    let text = "[mpc]\nqp_shortcut = false\n[mpc.qp]\nmax_iter = 1\n[scenario]\nduration = 1.0\n";
    std::fs::write(&cfg, text).unwrap();
    let (json, csv) = (dir.path().join("run.json"), dir.path().join("run.csv"));
    let o = flowguide(&[
        "simulate",
        "--config",
        s(&cfg),
        "--no-timing",
        "--out",
        s(&json),
        "--csv",
        s(&csv),
    ]);
    ok(&o);
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(doc["params"]["mpc"]["qp"]["max_iter"], 1);
    let steps = doc["trajectory"].as_array().unwrap();
    assert_eq!(steps.len(), 10);
    assert!(steps.iter().all(|r| r["status"] == "fallback"), "{steps:?}");
    assert_eq!(doc["summary"]["fallbacks"], 10);
    let csv = String::from_utf8(std::fs::read(&csv).unwrap()).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 10);
    assert!(rows.iter().all(|l| l.ends_with(",fallback")), "{csv}");
}
