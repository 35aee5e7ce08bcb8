//! One closed-loop run of a config: the forecast `[flow]` loaded, the truth `[plant_flow]`
//! beside it, and who plans in which.
//!
//! | `[plant_flow]` | the planner plans in | the plant drifts in |
//! |---|---|---|
//! | absent | `[flow]` | `[flow]` (today's runs, bitwise) |
//! | set | `[flow]` (plus the on-line correction if `mpc.correction.mode = "bias"`) | the truth |
//! | set, `known = true` | the truth (the perfect-forecast baseline) | the truth |

use flowguide_core::flow::Flow;
use flowguide_core::mpc::Clock;
use std::sync::Arc;

use flowguide_core::mpc::ValueTable;
use flowguide_core::sim::{simulate_with, Run};

use crate::{Config, ConfigError, LoadedFlow};

/// A run and the flow its figures are drawn over (the forecast `[flow]`).
pub struct ClosedLoop {
    pub run: Run,
    pub flow: Flow,
}

impl Config {
    /// Runs the validated config's closed loop (see the [module](self)'s table);
    /// `progress(done, total)` after every step.
    pub fn run_closed_loop(
        &self,
        clock: &dyn Clock,
        keep_predictions: bool,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<ClosedLoop, ConfigError> {
        let forecast = self.load_flow()?;
        self.run_closed_loop_in(forecast, clock, keep_predictions, progress)
    }

    /// [`Config::run_closed_loop`] in the `forecast` already loaded by [`Config::load_flow`] on
    /// this config (the truth beside it is read about the forecast's epoch).
    pub fn run_closed_loop_in(
        &self,
        forecast: LoadedFlow,
        clock: &dyn Clock,
        keep_predictions: bool,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<ClosedLoop, ConfigError> {
        self.run_closed_loop_with(forecast, None, clock, keep_predictions, progress)
    }

    /// [`Config::run_closed_loop_in`] with the MPC's terminal value table (`terminal`: built
    /// or loaded by the caller for `[mpc.terminal] kind = "value"`; `None` for `"none"`).
    pub fn run_closed_loop_with(
        &self,
        forecast: LoadedFlow,
        terminal: Option<Arc<ValueTable>>,
        clock: &dyn Clock,
        keep_predictions: bool,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<ClosedLoop, ConfigError> {
        let wants = self.mpc.terminal.kind != flowguide_core::mpc::TerminalKind::None;
        if wants != terminal.is_some() {
            return Err(ConfigError::Invalid(flowguide_core::validate::invalid(
                "mpc.terminal.kind",
                if wants {
                    "this command cannot build the value table (use `flowguide simulate`)"
                } else {
                    "a value table was given with kind = \"none\""
                },
            )));
        }
        let truth = self.load_plant_flow(&forecast)?;
        let flow = forecast.flow;
        let known = self.plant_flow.as_ref().is_some_and(|p| p.known);
        let (m, sc) = (&self.mpc, &self.scenario);
        let run = match &truth {
            Some(t) if known => simulate_with(
                t,
                None::<&Flow>,
                m,
                sc,
                terminal,
                clock,
                keep_predictions,
                progress,
            ),
            _ => simulate_with(
                &flow,
                truth.as_ref(),
                m,
                sc,
                terminal,
                clock,
                keep_predictions,
                progress,
            ),
        };
        Ok(ClosedLoop { run, flow })
    }
}
