//! What the state machine asks of its runner.
//!
//! The machine ([`crate::Guidance`]) does no I/O: every handler returns its effects, in order,
//! and a runner performs them in that order ([`crate::run`] over UDP, [`crate::Inline`] on the
//! caller's thread): it sends the messages, persists the state through the store (a failed
//! save is handed back, [`crate::Guidance::on_save_failed`]) and runs the solves and the value
//! tables' builds off the I/O loop, handing each result back ([`crate::Guidance::on_solved`],
//! [`crate::Guidance::on_table`]).

use flowguide_core::mpc::ValueKey;
use flowguide_mavlink::dialect::MavMessage;

use crate::config::GuidanceConfig;
use crate::saved::SavedMission;
use crate::schedule::SolveJob;

/// One thing for the runner to do.
// Send is the hot path (every setpoint and report): a message is kept inline rather than
// allocated per send; the rare, larger states are boxed.
#[allow(clippy::large_enum_variant)]
pub enum Effect<F> {
    /// Send this message as this component.
    Send(MavMessage),
    /// Persist this state.
    Persist(StateChange),
    /// Run this MPC solve and hand its result back (boxed: it holds the controller).
    Solve(Box<SolveJob<F>>),
    /// Read or build the value table of this key off the I/O loop and hand it back
    /// ([`crate::Guidance::on_table`]; [`crate::tables`]).
    Table(Box<ValueKey>),
}

/// State that changed and is to be persisted: the whole of it, as it now stands.
#[derive(Debug, Clone, PartialEq)]
pub enum StateChange {
    /// The mission (items, current item, progress).
    Mission(SavedMission),
    /// The parameters: the configuration in force (boxed: it is the largest state by far).
    Params(Box<GuidanceConfig>),
}

impl StateChange {
    /// What changed, as the ground station is told when it cannot be saved.
    pub fn what(&self) -> &'static str {
        match self {
            StateChange::Mission(_) => "mission",
            StateChange::Params(_) => "params",
        }
    }
}

/// Pushing effects onto a list.
pub(crate) trait Push {
    fn send(&mut self, msg: MavMessage);
    fn persist(&mut self, change: StateChange);
}

impl<F> Push for Vec<Effect<F>> {
    fn send(&mut self, msg: MavMessage) {
        self.push(Effect::Send(msg));
    }

    fn persist(&mut self, change: StateChange) {
        self.push(Effect::Persist(change));
    }
}
