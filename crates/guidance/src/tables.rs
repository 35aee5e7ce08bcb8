//! The terminal cost-to-go's value tables ([`flowguide_core::mpc::terminal`]) with
//! `[mpc.terminal] kind = "value"`: one per goal (and per MPC weights), asked of the runner
//! when a solve is first due towards a goal, planned with once it is back.
//!
//! A table is built for one goal; the mission's goals change. So the guidance asks for the
//! table of the goal (and of the MPC settings) in force, as an [`crate::Effect::Table`]
//! holding its [`ValueKey`], once per key; the runner reads it from its cache or builds it off
//! the I/O loop (seconds) and hands it back ([`crate::Guidance::on_table`]). Until then, and
//! for a key whose table could not be had, the MPC plans without a terminal cost. The key
//! needs the forecast as a [`Flow`] ([`crate::Guidance::with_value_tables`]).
//!
//! With a table the guidance reports, with each solve, what the table predicts the vehicle
//! will pay from its state to the goal beyond holding station there from now on
//! ([`flowguide_core::mpc::ValueTable::over_holding`]): NAMED_VALUE_FLOAT `TOGO_J` (cost, as
//! `j_total`) and `TOGO_E` (energy, `sum |u|^2 dt`), model units.

use std::sync::Arc;

use flowguide_core::flow::{Flow, Vec2};
use flowguide_core::mpc::{MpcSettings, TerminalKind, ValueKey, ValueTable};

/// The tables in hand and the keys asked for.
#[derive(Debug, Default)]
pub struct Tables {
    /// The forecast the keys are built with; `None`: no tables (logged once).
    model: Option<Flow>,
    have: Vec<Arc<ValueTable>>,
    asked: Vec<ValueKey>,
    warned: bool,
}

/// Most tables kept (a mission of many goals keeps its latest ones).
const KEEP: usize = 16;

impl Tables {
    /// Tables built in `model`.
    pub fn new(model: Flow) -> Self {
        Self {
            model: Some(model),
            ..Self::default()
        }
    }

    /// The key of the table towards `goal` under `mpc`, if `mpc` asks for one.
    fn key(&mut self, mpc: &MpcSettings, goal: Vec2) -> Option<ValueKey> {
        if mpc.terminal.kind != TerminalKind::Value {
            return None;
        }
        let Some(model) = &self.model else {
            if !std::mem::replace(&mut self.warned, true) {
                tracing::warn!("mpc.terminal.kind = value, but this guidance has no forecast model for the tables: planning without");
            }
            return None;
        };
        Some(ValueKey::new(model, mpc, goal))
    }

    /// The table towards `goal` under `mpc` if in hand, and the key to ask the runner for if
    /// it is neither in hand nor asked for yet.
    pub fn lookup(
        &mut self,
        mpc: &MpcSettings,
        goal: Vec2,
    ) -> (Option<Arc<ValueTable>>, Option<ValueKey>) {
        let Some(key) = self.key(mpc, goal) else {
            return (None, None);
        };
        if let Some(t) = self.have.iter().find(|t| *t.key() == key) {
            return (Some(t.clone()), None);
        }
        if self.asked.contains(&key) {
            return (None, None);
        }
        self.asked.push(key.clone());
        (None, Some(key))
    }

    /// A table the runner brought back.
    pub fn insert(&mut self, table: Arc<ValueTable>) {
        self.have.retain(|t| t.key() != table.key());
        self.have.push(table);
        if self.have.len() > KEEP {
            self.have.remove(0);
        }
    }
}
