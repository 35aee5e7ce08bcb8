//! The offline closed loop: the MPC steering a simulated vehicle through the flow.
//!
//! At each step `m = 0..M-1` (`M = round(duration / dt)`, `t_m = t0 + m dt`): plan from the
//! true state `x_m`, apply the plan's first control `u_m` for one `dt` (zero-order hold), and
//! advance the plant by `plant_substeps` RK4 steps of `dx/dt = v(x, t) + u_m`.
//!
//! With `feedback = "prediction"` (the seed's sweep scripts: `fixvar("x", 0, var["x", 1])`)
//! the controller is not told the plant's state: from the second step on it plans from its
//! own previous plan's predicted next state (its model's RK4 step), and the plant only
//! records where the controls take the vehicle (falling back to the plant state if the
//! prediction is not finite).
//!
//! The run's metrics are [`crate::metrics`]'s, with the scenario's goal in force throughout and
//! each step's energy `dt |u_m|^2`; [`Summary::authors`] holds its sums over magnitudes (the
//! seed's code's).
//!
//! A flow with bounded data (a gridded file) is covered for `[t_m, t_m + N dt]` before each
//! step; a run stops early, with its [`RunEnd`], when the data cannot cover the next horizon
//! or the vehicle is on land or outside the grid. The metrics are then over the steps run.
//!
//! Each step is recorded as a [`StepRecord`] whose [`StepStatus`] says how its thrust came about.
//!
//! Truth apart from forecast ([`simulate_in`]): the controller plans in the forecast `flow`
//! while the plant drifts in its own `truth` (by default the forecast itself, [`simulate`]).
//! The controller knows the vehicle only by its fixes ([`crate::sensing`]: `scenario.sensing`,
//! by default the exact position at every step): at a step with a fix the
//! [`crate::estimate::Estimator`] learns from it, and the controller plans from the position
//! the estimator's model dead-reckons from the last fix (the fix itself at a step with one;
//! the Kalman filter's filtered position in `kalman`), in the forecast with the estimator's
//! correction (`mpc.correction.mode`; `off`: the forecast alone).
//!
//! With a terminal value table towards the scenario's goal ([`simulate_with`]) each record
//! holds what the table predicts is left to pay from the told state to the run's end
//! (`to_go`: cost as `j_total`, energy as `energy`), and the summary compares those
//! predictions with what the rest of the run spent ([`ToGoCheck`]).

use serde::{Deserialize, Serialize};

use crate::dynamics::step;
use crate::estimate::{CorrectionReport, Estimator};
use crate::flow::{FlowField, Place, Vec2};
use crate::metrics::{metrics, Magnitudes, Metrics, Sample};
use crate::mpc::terminal::ToGo;
use crate::mpc::{Clock, Controller, MpcSettings, Plan, PlanStatus};
use crate::sensing::{SensingSettings, Sensor};
use crate::validate::{check_min, invalid, InvalidField};

/// The state the controller plans from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Feedback {
    /// The plant's state (closed loop).
    Plant,
    /// The controller's own prediction of it (the seed's sweep scripts).
    Prediction,
}

impl std::str::FromStr for Feedback {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::validate::variant_from_str(s)
    }
}

/// The closed-loop scenario: where the vehicle starts, where it goes, for how long.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Start position `[x, y]` (model units). Default the seed's `[2, 1]`.
    pub start: Vec2,
    /// Goal position `[x, y]` (model units). Default the seed's `[0.5, 0.5]`.
    pub goal: Vec2,
    /// Model time at the start (model time units). Default 0.
    pub t0: f64,
    /// Length of the run (model time units). Default 80 (800 steps of 0.1, the seed's code).
    pub duration: f64,
    /// RK4 substeps per control step in the simulated plant. Default 10 (1 = the seed's scheme).
    pub plant_substeps: usize,
    /// What the controller plans from: `plant` (default) or `prediction`.
    pub feedback: Feedback,
    /// How the vehicle is fixed (default: exactly, at every step).
    #[serde(skip_serializing_if = "SensingSettings::is_default")]
    pub sensing: SensingSettings,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            start: [2.0, 1.0],
            goal: [0.5, 0.5],
            t0: 0.0,
            duration: 80.0,
            plant_substeps: 10,
            feedback: Feedback::Plant,
            sensing: SensingSettings::default(),
        }
    }
}

impl Scenario {
    /// Checks every field against the flow's `domain` and the control step `dt`; the error
    /// names the first bad one.
    pub fn validate(&self, domain: &crate::flow::Domain, dt: f64) -> Result<(), InvalidField> {
        for (name, p) in [("scenario.start", self.start), ("scenario.goal", self.goal)] {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(invalid(name, format!("must be finite, got {p:?}")));
            }
            if !domain.contains(p) {
                return Err(invalid(
                    name,
                    format!(
                        "{p:?} is outside the flow domain [{}, {}] x [{}, {}]",
                        domain.x_min, domain.x_max, domain.y_min, domain.y_max
                    ),
                ));
            }
        }
        check_min("scenario.t0", self.t0, f64::NEG_INFINITY, false)?;
        check_min("scenario.duration", self.duration, 0.0, true)?;
        if self.duration < dt {
            return Err(invalid(
                "scenario.duration",
                format!(
                    "must be at least one step (mpc.dt = {dt}), got {}",
                    self.duration
                ),
            ));
        }
        if self.plant_substeps == 0 || self.plant_substeps > 10_000 {
            return Err(invalid("scenario.plant_substeps", "must be in 1..=10000"));
        }
        self.sensing.validate()
    }

    /// Number of control steps `M = round(duration / dt)`.
    pub fn steps(&self, dt: f64) -> usize {
        (self.duration / dt).round() as usize
    }
}

/// How a step's thrust came about: a [`PlanStatus`] without its details, or a step flown over
/// MAVLink (a mission scored from the vehicle's log). Serialised as its name (`converged`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepStatus {
    /// [`PlanStatus::Converged`].
    Converged,
    /// [`PlanStatus::IterationLimit`].
    IterationLimit,
    /// [`PlanStatus::RealTime`].
    RealTime,
    /// [`PlanStatus::Fallback`] (the reason is in the plan, not in the record).
    Fallback,
    /// The thrust was a setpoint sent to the vehicle over MAVLink.
    Mavlink,
}

impl StepStatus {
    /// The serialised name (as in the run JSON and CSV).
    pub fn name(self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::IterationLimit => "iteration_limit",
            Self::RealTime => "real_time",
            Self::Fallback => "fallback",
            Self::Mavlink => "mavlink",
        }
    }
}

impl std::fmt::Display for StepStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl From<&PlanStatus> for StepStatus {
    fn from(s: &PlanStatus) -> Self {
        match s {
            PlanStatus::Converged => Self::Converged,
            PlanStatus::IterationLimit => Self::IterationLimit,
            PlanStatus::RealTime => Self::RealTime,
            PlanStatus::Fallback(_) => Self::Fallback,
        }
    }
}

/// One control step of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Model time at which `u` is applied.
    pub t: f64,
    /// Position (east) where `u` is applied.
    pub x: f64,
    /// Position (north).
    pub y: f64,
    /// Applied thrust, east.
    pub ux: f64,
    /// Applied thrust, north.
    pub uy: f64,
    /// The true flow (the plant's) at `(x, y, t)`, east.
    pub vx: f64,
    /// The true flow at `(x, y, t)`, north.
    pub vy: f64,
    /// The forecast's flow at `(x, y, t)`, when the truth is a flow of its own.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub forecast: Option<Vec2>,
    /// The correction the controller planned with, when correction is on.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub correction: Option<Vec2>,
    /// SQP iterations of this step's solve.
    pub iterations: u32,
    /// Solve time (milliseconds) by the caller's clock.
    pub solve_ms: f64,
    /// How the thrust came about.
    pub status: StepStatus,
    /// The predicted states `x_0..x_N`, if asked for.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub predicted: Option<Vec<Vec2>>,
    /// The planned controls `u_0..u_{N-1}`, if predictions were asked for.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub predicted_controls: Option<Vec<Vec2>>,
    /// What the terminal value table predicts is left to pay from the state the controller
    /// was told to the run's end ([`crate::mpc::ValueTable::to_go`]), when it plans with one.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub to_go: Option<ToGo>,
}

impl StepRecord {
    /// Thrust `u` applied at `p` at model time `t` in the true flow `v`, come about as
    /// `status`, with no solve behind it (0 iterations, 0 ms), no forecast's flow, no
    /// correction and no predictions.
    pub fn new(t: f64, p: Vec2, u: Vec2, v: Vec2, status: StepStatus) -> Self {
        Self {
            t,
            x: p[0],
            y: p[1],
            ux: u[0],
            uy: u[1],
            vx: v[0],
            vy: v[1],
            forecast: None,
            correction: None,
            iterations: 0,
            solve_ms: 0.0,
            status,
            predicted: None,
            predicted_controls: None,
            to_go: None,
        }
    }

    /// [`StepRecord::new`] for the thrust of `plan`: its status, SQP iterations and solve
    /// time, and with `keep_predictions` its predicted states and controls.
    pub fn planned(t: f64, p: Vec2, u: Vec2, v: Vec2, plan: &Plan, keep_predictions: bool) -> Self {
        Self {
            iterations: plan.iterations,
            solve_ms: plan.solve_time_s * 1e3,
            predicted: keep_predictions.then(|| plan.x.clone()),
            predicted_controls: keep_predictions.then(|| plan.u.clone()),
            ..Self::new(t, p, u, v, StepStatus::from(&plan.status))
        }
    }

    /// With the forecast's flow at `(x, y, t)` (when the truth is a flow of its own) and the
    /// correction planned with (when correction is on).
    pub fn with_flows(self, forecast: Option<Vec2>, correction: Option<Vec2>) -> Self {
        Self {
            forecast,
            correction,
            ..self
        }
    }
}

/// Median, 95th percentile and maximum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    pub median: f64,
    pub p95: f64,
    pub max: f64,
}

impl Spread {
    /// The spread of `values` (all zero if empty). The median of an even count is the mean of
    /// the two middle values; p95 is the nearest-rank percentile.
    pub fn of(values: &[f64]) -> Self {
        if values.is_empty() {
            return Self {
                median: 0.0,
                p95: 0.0,
                max: 0.0,
            };
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
        let rank = ((0.95 * n as f64).ceil() as usize).clamp(1, n);
        Self {
            median,
            p95: v[rank - 1],
            max: v[n - 1],
        }
    }
}

/// Iteration counts: median and maximum.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct IterationSpread {
    pub median: f64,
    pub max: u32,
}

/// The metrics of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub j_total: f64,
    pub j_state: f64,
    pub j_control: f64,
    pub state_error: f64,
    pub energy: f64,
    /// Control steps `M`.
    pub steps: usize,
    /// State after the last step.
    #[serde(rename = "final")]
    pub final_state: Vec2,
    /// `|final - goal|`.
    pub final_error: f64,
    /// Steps whose plan was a fallback.
    pub fallbacks: usize,
    /// Steps whose solve stopped at the iteration cap.
    pub iteration_limits: usize,
    pub solve_ms: Spread,
    pub sqp_iterations: IterationSpread,
    /// Interior-point iterations summed over the run (QPs solved by Clarabel).
    pub qp_iterations_total: u64,
    /// QPs solved by the active-set shortcut, and all QPs, over the run.
    pub qp_shortcuts_total: u64,
    pub qps_total: u64,
    /// QPs solved by the Riccati interior point over the run; Clarabel solved the rest
    /// (`qps_total - qp_shortcuts_total - qp_ipm_total`).
    #[serde(default)]
    pub qp_ipm_total: u64,
    /// The seed's code's sums over magnitudes ([`crate::metrics`]).
    pub authors: Magnitudes,
    /// The on-line correction's final estimate and counts, when correction is on.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub correction: Option<CorrectionReport>,
    /// The value table's predictions of what was left to pay, against what the rest of the
    /// run spent, at [`TO_GO_CHECKS`] of the run, when the controller plans with a table.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub to_go: Option<Vec<ToGoCheck>>,
}

/// The fractions of a run's steps at which [`Summary::to_go`] compares prediction and spending.
pub const TO_GO_CHECKS: [f64; 4] = [0.0, 0.25, 0.5, 0.75];

/// At model time `t` (a step's): what the table predicted was left to pay to the run's end,
/// and what the steps from there spent (the same metrics as the summary's `j_total` and
/// `energy`, summed over those steps).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ToGoCheck {
    pub t: f64,
    pub predicted: ToGo,
    pub spent: ToGo,
}

impl std::fmt::Display for ToGoCheck {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "from t = {:.2}: predicted j_total {:.6}, energy {:.6}; spent {:.6}, {:.6}",
            self.t, self.predicted.cost, self.predicted.energy, self.spent.cost, self.spent.energy
        )
    }
}

/// [`ToGoCheck`]s at the steps [`TO_GO_CHECKS`] of `records` (those with a prediction), the
/// spending summed by [`metrics`] over `samples` from that step to the end (`last`: the state
/// after the last step).
pub fn to_go_checks(
    records: &[StepRecord],
    samples: &[Sample],
    last: Vec2,
    s: &MpcSettings,
) -> Vec<ToGoCheck> {
    let n = records.len().min(samples.len());
    let goal = samples.last().map_or(last, |x| x.goal);
    let mut out: Vec<ToGoCheck> = Vec::new();
    for f in TO_GO_CHECKS {
        let k = ((f * n as f64).floor() as usize).min(n.saturating_sub(1));
        let Some(predicted) = records.get(k).and_then(|r| r.to_go) else {
            continue;
        };
        if out.last().is_some_and(|c| c.t == records[k].t) {
            continue;
        }
        let m = metrics(&samples[k..n], last, goal, s);
        out.push(ToGoCheck {
            t: records[k].t,
            predicted,
            spent: ToGo {
                cost: m.j_total,
                energy: m.energy,
            },
        });
    }
    out
}

impl Summary {
    /// The summary of `steps` steps with the metrics `m`, ending at `final_state`, with no
    /// solver statistics (zero counts, zero spreads).
    pub fn of_metrics(m: &Metrics, steps: usize, final_state: Vec2) -> Self {
        Self {
            j_total: m.j_total,
            j_state: m.j_state,
            j_control: m.j_control,
            state_error: m.state_error,
            energy: m.energy,
            steps,
            final_state,
            final_error: m.final_error,
            fallbacks: 0,
            iteration_limits: 0,
            solve_ms: Spread::of(&[]),
            sqp_iterations: IterationSpread::default(),
            qp_iterations_total: 0,
            qp_shortcuts_total: 0,
            qps_total: 0,
            qp_ipm_total: 0,
            authors: m.authors,
            correction: None,
            to_go: None,
        }
    }
}

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RunEnd {
    /// All `M` steps ran.
    Completed,
    /// The flow's data do not cover the horizon of the step at model time `t`.
    DataEnded { t: f64, reason: String },
    /// The vehicle is on land at `(x, y)` at model time `t`.
    Aground { t: f64, x: f64, y: f64 },
    /// The vehicle left the flow's grid at `(x, y)` at model time `t`.
    LeftGrid { t: f64, x: f64, y: f64 },
}

impl RunEnd {
    /// Whether the run ran all its steps.
    pub fn is_completed(&self) -> bool {
        *self == RunEnd::Completed
    }
}

/// A whole closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub records: Vec<StepRecord>,
    pub summary: Summary,
    /// Why it stopped.
    pub end: RunEnd,
}

/// Runs the closed loop of a validated scenario `sc` with the MPC `s` through `flow` (a clone
/// of it, whose data window the loop advances): the plant drifts in the flow it plans in.
/// `progress(done, total)` is called after every step.
pub fn simulate<F: FlowField + Clone>(
    flow: &F,
    s: &MpcSettings,
    sc: &Scenario,
    clock: &dyn Clock,
    keep_predictions: bool,
    progress: &mut dyn FnMut(usize, usize),
) -> Run {
    simulate_in(flow, None::<&F>, s, sc, clock, keep_predictions, progress)
}

/// [`simulate`] with the plant drifting in `truth` (`None`: in `flow`, the forecast). Each
/// record then holds the forecast's velocity beside the truth's.
pub fn simulate_in<F: FlowField + Clone, P: FlowField + Clone>(
    flow: &F,
    truth: Option<&P>,
    s: &MpcSettings,
    sc: &Scenario,
    clock: &dyn Clock,
    keep_predictions: bool,
    progress: &mut dyn FnMut(usize, usize),
) -> Run {
    simulate_with(flow, truth, s, sc, None, clock, keep_predictions, progress)
}

/// [`simulate_in`] with the controller's terminal value table (`mpc.terminal.kind = "value"`;
/// `None`: no terminal cost-to-go).
#[allow(clippy::too_many_arguments)]
pub fn simulate_with<F: FlowField + Clone, P: FlowField + Clone>(
    flow: &F,
    truth: Option<&P>,
    s: &MpcSettings,
    sc: &Scenario,
    terminal: Option<std::sync::Arc<crate::mpc::ValueTable>>,
    clock: &dyn Clock,
    keep_predictions: bool,
    progress: &mut dyn FnMut(usize, usize),
) -> Run {
    let m_total = sc.steps(s.dt);
    let mut flow = flow.clone();
    let flow = &mut flow;
    let mut truth = truth.cloned();
    let mut estimator = Estimator::new(&s.correction);
    let mut sensor = Sensor::new(&sc.sensing);
    let mut end = RunEnd::Completed;
    let mut ctl = Controller::new(s, sc.goal);
    // The table predicts what is left to pay only towards the goal it was built for.
    let predictor = terminal.clone().filter(|v| v.goal() == sc.goal);
    let t_end = sc.t0 + m_total as f64 * s.dt;
    ctl.set_terminal(terminal);
    let mut x = sc.start;
    // The controller's own prediction, with `feedback = "prediction"`.
    let mut predicted: Option<Vec2> = None;
    let mut records = Vec::with_capacity(m_total);
    let mut samples = Vec::with_capacity(m_total);
    let mut solve_ms = Vec::with_capacity(m_total);
    let mut iters = Vec::with_capacity(m_total);
    let (mut fallbacks, mut limits, mut qp_total) = (0usize, 0usize, 0u64);
    let (mut shortcuts, mut ipm_qps, mut qps) = (0u64, 0u64, 0u64);
    for m in 0..m_total {
        let t = sc.t0 + m as f64 * s.dt;
        if let Some(stop) = stop_reason(flow, truth.as_mut(), x, t, Some((s, &estimator))) {
            end = stop;
            break;
        }
        let flow = &*flow;
        if let Some(z) = sensor.fix(m, x) {
            estimator.fix(flow, z, t);
        }
        // The state the controller is told.
        let told = match (sc.feedback, predicted) {
            (Feedback::Prediction, Some(p)) => p,
            _ => estimator.state().unwrap_or(x),
        };
        // The model planned in, built once a step (the record's estimate is its offset).
        let model = estimator.is_on().then(|| estimator.model(flow, told, t));
        let plan: Plan = match &model {
            Some(m) => ctl.plan(m, told, t, clock),
            None => ctl.plan(flow, told, t, clock),
        };
        let u = plan.first_control();
        // The flow the vehicle drifts in: the truth, or the forecast itself.
        let plant: &dyn FlowField = match &truth {
            Some(p) => p,
            None => flow,
        };
        let v = plant.velocity(x, t);
        let forecast = truth.is_some().then(|| flow.velocity(x, t));
        samples.push(Sample::held(x, sc.goal, u, s.dt));
        match plan.status {
            PlanStatus::Fallback(_) => fallbacks += 1,
            PlanStatus::IterationLimit => limits += 1,
            _ => {}
        }
        qp_total += u64::from(plan.qp_iterations);
        shortcuts += u64::from(plan.shortcut_qps);
        ipm_qps += u64::from(plan.ipm_qps);
        qps += u64::from(plan.iterations);
        solve_ms.push(plan.solve_time_s * 1e3);
        iters.push(plan.iterations as f64);
        let correction = model.as_ref().map(|m| m.correction.offset(flow, told, t));
        let mut record = StepRecord::planned(t, x, u, v, &plan, keep_predictions)
            .with_flows(forecast, correction);
        record.to_go = predictor.as_ref().map(|v| v.to_go(told, t, t_end));
        records.push(record);
        x = step(plant, x, u, t, s.dt, sc.plant_substeps);
        estimator.advance(flow, u, t, s.dt, sc.plant_substeps);
        predicted = match (sc.feedback, plan.x.get(1)) {
            (Feedback::Prediction, Some(p)) if p[0].is_finite() && p[1].is_finite() => Some(*p),
            _ => None,
        };
        progress(m + 1, m_total);
    }
    if end.is_completed() {
        let t = sc.t0 + m_total as f64 * s.dt;
        if let Some(stop) = stop_reason(flow, truth.as_mut(), x, t, None) {
            end = stop;
        }
    }
    let met = metrics(&samples, x, sc.goal, s);
    let it_spread = Spread::of(&iters);
    let summary = Summary {
        fallbacks,
        iteration_limits: limits,
        solve_ms: Spread::of(&solve_ms),
        sqp_iterations: IterationSpread {
            median: it_spread.median,
            max: it_spread.max as u32,
        },
        qp_iterations_total: qp_total,
        qp_shortcuts_total: shortcuts,
        qps_total: qps,
        qp_ipm_total: ipm_qps,
        correction: estimator.active_report(),
        to_go: predictor.map(|_| to_go_checks(&records, &samples, x, s)),
        ..Summary::of_metrics(&met, records.len(), x)
    };
    Run {
        records,
        summary,
        end,
    }
}

/// Why the step at `(x, t)` cannot run: off the truth's water, or no forecast for the
/// horizon `[t, t + N dt]` of `next`'s plan (made resident with what its estimator reads,
/// [`Estimator::cover`]), or no truth for the step `[t, t + dt]`; `next = None` (after the
/// last step): no data at `t` itself.
fn stop_reason<F: FlowField, P: FlowField>(
    flow: &mut F,
    truth: Option<&mut P>,
    x: Vec2,
    t: f64,
    next: Option<(&MpcSettings, &Estimator)>,
) -> Option<RunEnd> {
    let place = match &truth {
        Some(p) => p.place(x),
        None => flow.place(x),
    };
    match place {
        Place::Land => {
            return Some(RunEnd::Aground {
                t,
                x: x[0],
                y: x[1],
            })
        }
        Place::OutsideGrid => {
            return Some(RunEnd::LeftGrid {
                t,
                x: x[0],
                y: x[1],
            })
        }
        Place::Water => {}
    }
    // Before a step: the plan's horizon in the forecast and the step in the truth; after the
    // last step: the time `t` itself in both.
    let (forecast, dt) = match next {
        Some((s, e)) => (e.cover(flow, t, s.horizon_end(t)), s.dt),
        None => (flow.cover(t, t), 0.0),
    };
    let covered = forecast.and_then(|()| truth.map_or(Ok(()), |p| p.cover(t, t + dt)));
    covered.err().map(|e| RunEnd::DataEnded {
        t,
        reason: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_of_known_values() {
        let s = Spread::of(&[5.0, 1.0, 3.0, 2.0, 4.0]);
        assert_eq!((s.median, s.max), (3.0, 5.0));
        assert_eq!(s.p95, 5.0);
        let s = Spread::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(s.median, 2.5);
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(Spread::of(&v).p95, 95.0);
    }

    /// Each status' display name is its serde name, so the CSV and the JSON agree.
    #[test]
    fn step_status_names_are_the_serde_names() {
        use serde::de::IntoDeserializer;
        use StepStatus::*;
        for s in [Converged, IterationLimit, RealTime, Fallback, Mavlink] {
            let de: serde::de::value::StrDeserializer<'_, serde::de::value::Error> =
                s.name().into_deserializer();
            assert_eq!(StepStatus::deserialize(de), Ok(s), "{s}");
        }
    }
}
