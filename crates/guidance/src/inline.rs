//! The synchronous runner: the machine's effects performed at once on the caller's thread, in
//! order (tests, simple loops). Messages are returned to the caller, state is persisted
//! through the store (if any), and a solve (or a value table's build) runs at once, its
//! answer's effects following the others.

use std::collections::VecDeque;
use std::ops::Deref;

use flowguide_core::flow::FlowField;
use flowguide_core::mpc::Clock;
use flowguide_mavlink::codec::Frame;
use flowguide_mavlink::dialect::MavMessage;

use crate::effect::Effect;
use crate::guidance::Guidance;
use crate::run::value_table;
use crate::store::Store;

/// A guidance whose effects are performed as they come.
pub struct Inline<F: FlowField> {
    guidance: Guidance<F>,
    store: Option<Store>,
    clock: Box<dyn Clock>,
}

impl<F: FlowField + Clone> Inline<F> {
    /// Runs `guidance`, persisting through `store`, timing solves with `clock`.
    pub fn new(guidance: Guidance<F>, store: Option<Store>, clock: impl Clock + 'static) -> Self {
        Self {
            guidance,
            store,
            clock: Box::new(clock),
        }
    }

    /// [`Guidance::on_frame`], performed: the messages to send.
    pub fn on_frame(&mut self, f: &Frame, now: f64) -> Vec<MavMessage> {
        let effects = self.guidance.on_frame(f, now);
        self.perform(effects)
    }

    /// [`Guidance::on_timer`], performed: the messages to send.
    pub fn on_timer(&mut self, now: f64) -> Vec<MavMessage> {
        let effects = self.guidance.on_timer(now);
        self.perform(effects)
    }

    fn perform(&mut self, effects: Vec<Effect<F>>) -> Vec<MavMessage> {
        let mut out = Vec::new();
        let mut queue = VecDeque::from(effects);
        while let Some(e) = queue.pop_front() {
            match e {
                Effect::Send(m) => out.push(m),
                Effect::Persist(change) => {
                    if let Some(Err(e)) = self.store.as_ref().map(|s| s.persist(&change)) {
                        out.push(self.guidance.on_save_failed(&change, &e));
                    }
                }
                Effect::Solve(job) => {
                    let solved = job.run(&*self.clock);
                    queue.extend(self.guidance.on_solved(solved));
                }
                Effect::Table(key) => {
                    let table = value_table(*key, self.store.as_ref());
                    queue.extend(self.guidance.on_table(table));
                }
            }
        }
        out
    }
}

impl<F: FlowField> Deref for Inline<F> {
    type Target = Guidance<F>;

    fn deref(&self) -> &Guidance<F> {
        &self.guidance
    }
}
