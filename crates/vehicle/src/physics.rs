//! The boat's physics: drift in the current plus its thrust. Pure (no sockets, no clock).
//!
//! State: position `x` (model frame: x east, y north, model units) and vehicle time `tau`
//! (integer microseconds since boot). One physics step of `h` vehicle seconds integrates
//! `dx/dt = v(x, t) + u` by one RK4 step of the core ([`flowguide_core::dynamics::step`]) over
//! `h / T_s` model time, the thrust `u` (model velocity, relative to the water) held over the
//! step. Energy is `sum |u|^2 h / T_s` in model units, the `dt sum |u_m|^2` of
//! `flowguide simulate`. What decides `u` is the autopilot's business ([`crate::control`]).

use flowguide_core::dynamics::step;
use flowguide_core::flow::{FlowField, Vec2};
use flowguide_core::frames::{ModelFrame, Ned};

/// The boat.
#[derive(Debug, Clone)]
pub struct Boat {
    pub frames: ModelFrame,
    /// Position (model units).
    pub pos: Vec2,
    /// Vehicle time since boot (µs).
    pub tau_us: u64,
    /// Thrust of the last step (model units).
    pub thrust: Vec2,
    /// Actuation energy so far (model units).
    pub energy: f64,
}

impl Boat {
    /// A boat at `start` (model), at boot.
    pub fn new(frames: ModelFrame, start: Vec2) -> Self {
        Self {
            frames,
            pos: start,
            tau_us: 0,
            thrust: [0.0, 0.0],
            energy: 0.0,
        }
    }

    /// Vehicle time (s).
    pub fn tau_s(&self) -> f64 {
        self.tau_us as f64 * 1e-6
    }

    /// Model time now.
    pub fn model_time(&self) -> f64 {
        self.frames.model_time(self.tau_s())
    }

    /// Position, LOCAL_NED metres.
    pub fn ned(&self) -> Ned {
        self.frames.model_to_ned(self.pos)
    }

    /// Advances one step of `h_us` with thrust `u` (model units).
    pub fn step<F: FlowField + ?Sized>(&mut self, flow: &F, u: Vec2, h_us: u64) {
        let h = h_us as f64 * 1e-6 / self.frames.time_scale_s;
        let next = step(flow, self.pos, u, self.model_time(), h, 1);
        // NaN quarantine: a non-finite model value leaves the boat where it was.
        if next[0].is_finite() && next[1].is_finite() {
            self.pos = next;
        }
        self.thrust = u;
        self.energy += (u[0] * u[0] + u[1] * u[1]) * h;
        self.tau_us += h_us;
    }

    /// The current at the boat (model units).
    pub fn flow<F: FlowField + ?Sized>(&self, flow: &F) -> Vec2 {
        flow.velocity(self.pos, self.model_time())
    }

    /// Velocity over the ground, NED m/s: current plus the last step's thrust.
    pub fn ground_velocity<F: FlowField + ?Sized>(&self, flow: &F) -> Ned {
        let w = self.flow(flow);
        let u = self.thrust;
        self.frames
            .model_velocity_to_ned([w[0] + u[0], w[1] + u[1]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flowguide_core::flow::DoubleGyre;

    const STEP_US: u64 = 20_000;

    #[test]
    fn energy_is_the_thrust_squared_over_model_time() {
        let flow = DoubleGyre::default();
        let mut b = Boat::new(ModelFrame::default(), [1.0, 0.5]);
        for _ in 0..151 {
            b.step(&flow, [0.0, 0.1], STEP_US);
        }
        // |u|^2 = 0.01 for 3.02 s = 3.02 / 80 model units.
        let want = 0.01 * 3.02 / 80.0;
        assert!((b.energy - want).abs() < 1e-12, "{} vs {want}", b.energy);
        assert_eq!(b.tau_us, 3_020_000);
    }

    #[test]
    fn drifts_with_the_flow_without_thrust() {
        let flow = DoubleGyre::default();
        let mut b = Boat::new(ModelFrame::default(), [1.0, 0.5]);
        let p0 = b.pos;
        for _ in 0..100 {
            b.step(&flow, [0.0, 0.0], STEP_US);
        }
        let moved = (b.pos[0] - p0[0]).hypot(b.pos[1] - p0[1]);
        assert!(moved > 0.0);
        assert_eq!(b.energy, 0.0);
    }
}
