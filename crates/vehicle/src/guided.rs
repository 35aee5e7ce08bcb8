//! GUIDED's targets (also in force in AUTO inside a NAV_GUIDED_ENABLE item), as ArduPilot
//! Rover's `mode_guided.cpp` keeps them; positions in LOCAL_NED metres, velocities in m/s,
//! times in vehicle µs.
//!
//! * **Velocity** (SET_POSITION_TARGET_LOCAL_NED / _GLOBAL_INT with a velocity-only mask): held
//!   until renewed; older than GUID_TIMEOUT, the thrust stops ([`Event::SetpointTimeout`]).
//!   ArduPilot's boat would loiter instead; here it drifts, so that all the thrust a companion
//!   sees is its own.
//! * **Position** (SET_POSITION_TARGET_* with a position mask, DO_REPOSITION, MISSION_ITEM with
//!   current = 2): the autopilot drives there itself ([`crate::nav`]), says MISSION_ITEM_REACHED
//!   0 on arrival (within WP_RADIUS, or past the finish line) and then keeps station where it
//!   arrived. Position targets never time out. A new one is reported to every link at once
//!   ([`Event::Target`]): a companion streaming velocities hears of it even when its next
//!   setpoint, already on its way, replaces it before the streamed report is due.
//! * **None** (on entering GUIDED): no thrust; ArduPilot's boat would hold its position.
//!
//! The latest target replaces the one before, whichever kind.

use flowguide_core::frames::Ned;

use crate::event::Event;
use crate::nav::{reached, Leg, Steer};

/// The target in force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    None,
    Velocity {
        v: Ned,
        at_us: u64,
    },
    Position {
        leg: Leg,
        /// Where the boat was when it arrived (it keeps station there).
        arrived_at: Option<Ned>,
    },
}

/// What GUIDED steers by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guided {
    pub target: Target,
}

impl Default for Guided {
    fn default() -> Self {
        Self {
            target: Target::None,
        }
    }
}

impl Guided {
    /// A velocity (m/s through the water) from now (`tau_us`).
    pub fn set_velocity(&mut self, v: Ned, tau_us: u64) {
        self.target = Target::Velocity { v, at_us: tau_us };
    }

    /// A point to drive to from `pos`.
    pub fn set_position(&mut self, pos: Ned, dest: Ned) {
        self.target = Target::Position {
            leg: Leg { origin: pos, dest },
            arrived_at: None,
        };
    }

    /// The point aimed at, if the target is one.
    pub fn destination(&self) -> Option<Ned> {
        match self.target {
            Target::Position { leg, .. } => Some(leg.dest),
            _ => None,
        }
    }

    /// The steering at `pos`, vehicle time `tau_us`, with the timeout and acceptance radius
    /// in force; what happened goes to `events`.
    pub fn steer(
        &mut self,
        pos: Ned,
        tau_us: u64,
        timeout_us: u64,
        radius_m: f64,
        events: &mut Vec<Event>,
    ) -> Steer {
        match &mut self.target {
            Target::None => Steer::Idle,
            Target::Velocity { v, at_us } => {
                if tau_us.saturating_sub(*at_us) > timeout_us {
                    self.target = Target::None;
                    events.push(Event::SetpointTimeout);
                    Steer::Idle
                } else {
                    Steer::Velocity(*v)
                }
            }
            Target::Position { leg, arrived_at } => {
                if let Some(at) = arrived_at {
                    return Steer::Loiter(*at);
                }
                if reached(pos, *leg, radius_m) {
                    *arrived_at = Some(pos);
                    events.push(Event::Reached(0));
                    events.push(Event::info("Reached destination"));
                    return Steer::Loiter(pos);
                }
                Steer::Goto(*leg)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ned(north: f64, east: f64) -> Ned {
        Ned { north, east }
    }

    #[test]
    fn velocity_times_out_position_arrives_once() {
        let mut g = Guided::default();
        let mut ev = Vec::new();
        assert_eq!(
            g.steer(ned(0.0, 0.0), 0, 3_000_000, 2.0, &mut ev),
            Steer::Idle
        );
        g.set_velocity(ned(0.1, 0.0), 1_000_000);
        assert_eq!(
            g.steer(ned(0.0, 0.0), 4_000_000, 3_000_000, 2.0, &mut ev),
            Steer::Velocity(ned(0.1, 0.0))
        );
        assert_eq!(
            g.steer(ned(0.0, 0.0), 4_000_001, 3_000_000, 2.0, &mut ev),
            Steer::Idle
        );
        assert_eq!(ev, vec![Event::SetpointTimeout]);
        ev.clear();
        g.set_position(ned(0.0, 0.0), ned(10.0, 0.0));
        assert!(matches!(
            g.steer(ned(5.0, 0.0), 0, 1, 2.0, &mut ev),
            Steer::Goto(_)
        ));
        assert_eq!(
            g.steer(ned(8.5, 0.0), 0, 1, 2.0, &mut ev),
            Steer::Loiter(ned(8.5, 0.0))
        );
        assert_eq!(
            g.steer(ned(7.0, 1.0), 0, 1, 2.0, &mut ev),
            Steer::Loiter(ned(8.5, 0.0))
        );
        assert_eq!(ev.iter().filter(|e| **e == Event::Reached(0)).count(), 1);
    }
}
