//! The whole-mission optimum: the open-loop optimal control of an entire scenario, the
//! yardstick every receding-horizon run is measured against.
//!
//! # The problem
//!
//! Over the scenario's `M = round(duration / dt)` steps from `x_0 = start` at `t_0`:
//!
//! ```text
//! minimize    J = dt * sum_{m=0}^{M-1} [ Q |x_m - g|^2 + R |u_m|^2 ]
//! subject to  x_{m+1} = Phi(x_m, u_m, t_m)      (RK4 with the plant's substeps)
//!             the MPC's thrust limit (box or round)
//! ```
//!
//! This is the closed loop's `j_total` ([`crate::metrics`]) of the thrust sequence `u`: the
//! same stage cost, the same step, the same integrator as the simulated plant. It is the MPC
//! problem of [`crate::mpc`] with `T_H = duration`, `model_substeps = plant_substeps` and no
//! terminal weight, solved by the same SQP ([`crate::mpc::Sqp`]) over the whole mission.
//! Model frame and units as everywhere: x east, y north, model lengths and times.
//!
//! The problem is not convex (a vehicle can pass a gyre on either side: at the seed's R/Q 2
//! the SQP ends at 7.85 from the MPCs' closed loops and at 195 from no thrust), so the SQP is
//! started ([`solve_one`]) from several thrust sequences ([`Start`]: no thrust, the closed
//! loops of receding-horizon MPCs, with or without the terminal cost-to-go, given ones) and
//! the best local optimum kept ([`best`]); it is the best found, an upper bound on the true
//! optimum. Each local optimum is re-scored by rolling its thrusts out through the plant
//! ([`rollout`]), so the `j_total` reported is the closed loop's metric of that thrust
//! sequence, not the solver's own (they agree to the dynamics' defect).

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::flow::{FlowField, Place, Vec2};
use crate::metrics::{metrics, Metrics, Sample};
use crate::mpc::{Iterate, MpcSettings, Sqp, SqpStatus, Thrust, ValueTable};
use crate::sim::Scenario;
use crate::validate::{check_min, invalid, InvalidField};

/// The whole-mission solve's settings (`[optimal]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OptimumSettings {
    /// SQP iteration cap of each start. Default 300.
    pub max_iterations: u32,
    /// KKT-residual tolerance (infinity norm) of a converged solve. Default 1e-7.
    pub kkt_tol: f64,
    /// Horizons `T_H` (model time) of the receding-horizon closed loops whose thrusts are
    /// starts; the MPC's own settings otherwise. Default `[2, 4, 7.5, 12]`.
    pub start_horizons: Vec<f64>,
    /// Horizons of the closed loops with the terminal cost-to-go that are starts too, when
    /// the MPC has one (`[mpc.terminal] kind = "value"`). Default `[2, 4]`.
    pub value_horizons: Vec<f64>,
}

impl Default for OptimumSettings {
    fn default() -> Self {
        Self {
            max_iterations: 300,
            kkt_tol: 1e-7,
            start_horizons: vec![2.0, 4.0, 7.5, 12.0],
            value_horizons: vec![2.0, 4.0],
        }
    }
}

impl OptimumSettings {
    /// Whether these are the defaults (a run document then leaves them out).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self, dt: f64) -> Result<(), InvalidField> {
        if self.max_iterations == 0 {
            return Err(invalid("optimal.max_iterations", "must be >= 1"));
        }
        check_min("optimal.kkt_tol", self.kkt_tol, 0.0, true)?;
        for (name, hs) in [
            ("optimal.start_horizons", &self.start_horizons),
            ("optimal.value_horizons", &self.value_horizons),
        ] {
            for h in hs {
                check_min(name, *h, 0.0, true)?;
                if *h < dt * (1.0 - 1e-9) {
                    return Err(invalid(
                        name,
                        format!("each must be at least one step (mpc.dt = {dt}), got {h}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Where a start's thrust sequence came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StartKind {
    /// No thrust at all: the vehicle drifts.
    Drift,
    /// The closed loop of the receding-horizon MPC with this horizon (model time), with the
    /// terminal value table (`value`) or without.
    Mpc { horizon: f64, value: bool },
    /// A thrust sequence given by the caller (e.g. another solver's).
    Given { name: String },
}

/// A thrust sequence to start the SQP from, `u_0..u_{M-1}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Start {
    pub kind: StartKind,
    pub u: Vec<Vec2>,
}

/// How one start's solve ended.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalOptimum {
    pub kind: StartKind,
    /// The start's own metrics (its thrusts rolled out through the plant).
    pub start: Metrics,
    /// The solve's end.
    pub status: SqpStatus,
    pub iterations: u32,
    pub kkt_residual: f64,
    /// The optimised thrusts, `u_0..u_{M-1}`.
    pub u: Vec<Vec2>,
    /// Their rollout through the plant, `x_0..x_M`.
    pub x: Vec<Vec2>,
    /// The rollout's metrics: `metrics.j_total` is the closed loop's metric of `u`.
    pub metrics: Metrics,
    /// Whether the rollout stays in water on the grid (a gridded flow's land or edge).
    pub in_water: bool,
}

/// Why a whole-mission solve cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptimumError {
    #[error(transparent)]
    Invalid(#[from] InvalidField),
    /// A start's length is not the scenario's step count.
    #[error("a start has {got} thrusts, the scenario has {steps} steps")]
    StartLength { got: usize, steps: usize },
}

/// Whether the scenario is short enough for one whole-mission solve (at most
/// [`crate::mpc::MAX_INTERVALS`] steps, the MPC's own bound).
pub fn check_length(s: &MpcSettings, sc: &Scenario) -> Result<(), InvalidField> {
    let steps = sc.steps(s.dt);
    if steps > crate::mpc::MAX_INTERVALS {
        return Err(invalid(
            "scenario.duration",
            format!(
                "the whole-mission solve takes at most {} steps, got {steps}",
                crate::mpc::MAX_INTERVALS
            ),
        ));
    }
    Ok(())
}

/// The MPC settings of the whole-mission problem: `s` over `T_H = M dt` with the plant's
/// substeps, no terminal weight or cost-to-go, no correction, SQP with the solve's own cap
/// and tolerance.
pub fn whole_settings(s: &MpcSettings, sc: &Scenario, o: &OptimumSettings) -> MpcSettings {
    let steps = sc.steps(s.dt);
    MpcSettings {
        horizon: steps as f64 * s.dt,
        model_substeps: sc.plant_substeps,
        q_terminal: 0.0,
        max_iterations: o.max_iterations,
        kkt_tol: o.kkt_tol,
        warm_start: false,
        correction: Default::default(),
        terminal: Default::default(),
        ..s.clone()
    }
}

/// Rolls `u` out through the plant from the scenario's start: the states `x_0..x_M`, their
/// metrics (the closed loop's), and whether every state is in water.
pub fn rollout<F: FlowField + ?Sized>(
    flow: &F,
    s: &MpcSettings,
    sc: &Scenario,
    u: &[Vec2],
) -> (Vec<Vec2>, Metrics, bool) {
    let mut x = Vec::with_capacity(u.len() + 1);
    let mut samples = Vec::with_capacity(u.len());
    let mut p = sc.start;
    let mut wet = flow.place(p) == Place::Water;
    x.push(p);
    for (m, um) in u.iter().enumerate() {
        let t = sc.t0 + m as f64 * s.dt;
        samples.push(Sample::held(p, sc.goal, *um, s.dt));
        p = crate::dynamics::step(flow, p, *um, t, s.dt, sc.plant_substeps);
        wet &= flow.place(p) == Place::Water;
        x.push(p);
    }
    let met = metrics(&samples, p, sc.goal, s);
    (x, met, wet)
}

/// The start [`StartKind::Mpc`]: the thrusts of the closed loop of the MPC `s` with the
/// horizon `horizon` and the terminal value table `value` (if any), planning in the flow the
/// plant drifts in, `flow` (the scenario's feedback and fixes, no correction), and the loop's
/// own summary; `None` if the loop stopped before the scenario's end.
pub fn mpc_start<F: FlowField + Clone>(
    flow: &F,
    s: &MpcSettings,
    sc: &Scenario,
    horizon: f64,
    value: Option<Arc<ValueTable>>,
    progress: &mut dyn FnMut(usize, usize),
) -> Option<(Start, crate::sim::Summary)> {
    let m = MpcSettings {
        horizon,
        correction: Default::default(),
        ..s.clone()
    };
    let kind = StartKind::Mpc {
        horizon,
        value: value.is_some(),
    };
    let run = crate::sim::simulate_with(
        flow,
        None::<&F>,
        &m,
        sc,
        value,
        &crate::mpc::NoClock,
        false,
        progress,
    );
    run.end.is_completed().then(|| {
        let u = run.records.iter().map(|r| [r.ux, r.uy]).collect();
        (Start { kind, u }, run.summary)
    })
}

/// `u` moved onto the thrust limit where it lies outside it (a start from another solver
/// may overshoot by its tolerance).
fn clamp(u: Vec2, s: &MpcSettings) -> Vec2 {
    match s.thrust {
        Thrust::Box => [u[0].clamp(-s.umax, s.umax), u[1].clamp(-s.umax, s.umax)],
        Thrust::Round => {
            let n = u[0].hypot(u[1]);
            if n > s.umax {
                [u[0] * s.umax / n, u[1] * s.umax / n]
            } else {
                u
            }
        }
    }
}

/// Solves the whole mission of the validated scenario `sc` with the MPC's weights `s` in
/// `flow` (already covering `[t_0, t_0 + M dt]`) from the start `st`: the SQP of
/// [`whole_settings`] from `st`'s thrusts (moved onto the thrust limit) and their rollout.
/// Starts are independent: the caller may solve them in any order, or in parallel, and gets
/// bitwise the same local optima.
pub fn solve_one<F: FlowField + ?Sized>(
    flow: &F,
    s: &MpcSettings,
    sc: &Scenario,
    o: &OptimumSettings,
    st: &Start,
) -> Result<LocalOptimum, OptimumError> {
    o.validate(s.dt)?;
    check_length(s, sc)?;
    let steps = sc.steps(s.dt);
    if st.u.len() != steps {
        return Err(OptimumError::StartLength {
            got: st.u.len(),
            steps,
        });
    }
    let w = whole_settings(s, sc, o);
    let mut sqp = Sqp::new(&w);
    let u0: Vec<Vec2> = st.u.iter().map(|u| clamp(*u, &w)).collect();
    let (x0, start, _) = rollout(flow, s, sc, &u0);
    let mut it = Iterate::cold(flow, &w, sc.start, sc.t0);
    it.x = x0;
    it.u = u0;
    let res = sqp.solve(flow, sc.goal, sc.t0, &mut it, w.max_iterations, false);
    let (x, met, in_water) = rollout(flow, s, sc, &it.u);
    Ok(LocalOptimum {
        kind: st.kind.clone(),
        start,
        status: res.status,
        iterations: res.iterations,
        kkt_residual: res.kkt_residual,
        u: it.u,
        x,
        metrics: met,
        in_water,
    })
}

/// The index of the lowest `j_total` among the local optima that stay in water and are
/// finite (`None` if there is none).
pub fn best(optima: &[LocalOptimum]) -> Option<usize> {
    optima
        .iter()
        .enumerate()
        .filter(|(_, o)| o.in_water && o.metrics.j_total.is_finite())
        .min_by(|a, b| a.1.metrics.j_total.total_cmp(&b.1.metrics.j_total))
        .map(|(i, _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_fields() {
        let bad = |f: fn(&mut OptimumSettings)| {
            let mut o = OptimumSettings::default();
            f(&mut o);
            o.validate(0.1).unwrap_err().field
        };
        assert_eq!(bad(|o| o.max_iterations = 0), "optimal.max_iterations");
        assert_eq!(bad(|o| o.kkt_tol = f64::NAN), "optimal.kkt_tol");
        assert_eq!(
            bad(|o| o.start_horizons = vec![0.05]),
            "optimal.start_horizons"
        );
        assert_eq!(
            bad(|o| o.value_horizons = vec![f64::NAN]),
            "optimal.value_horizons"
        );
    }

    #[test]
    fn clamp_keeps_the_limit() {
        let s = MpcSettings::default();
        assert_eq!(clamp([0.3, -0.05], &s), [0.1, -0.05]);
        let r = MpcSettings {
            thrust: Thrust::Round,
            ..MpcSettings::default()
        };
        let c = clamp([0.3, 0.4], &r);
        assert!((c[0].hypot(c[1]) - 0.1).abs() < 1e-15);
    }
}
