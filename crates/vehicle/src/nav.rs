//! The autopilot's own navigation, as ArduPilot Rover's AUTO, GUIDED position targets, RTL and
//! LOITER do it, and ignoring the current (it has no model of it). Pure functions of the
//! position, the target and the speed limit, in LOCAL_NED metres and m/s; the result is the
//! velocity the boat commands through the water.
//!
//! * **Going to a point** ([`toward`]): straight at it from where the boat is, at `speed`
//!   (WP_SPEED, or what DO_CHANGE_SPEED set). A cross-current pushes the boat off the line it
//!   started on; each step it turns toward the point again, so its track bends downstream.
//! * **Arrival** ([`reached`]): within the acceptance radius (WP_RADIUS), or past the finish line
//!   (the line through the point perpendicular to the leg from where the leg began), as
//!   `AR_WPNav` decides.
//! * **Keeping station** ([`loiter`], Rover's `mode_loiter.cpp`): nothing within LOIT_RADIUS of
//!   the loiter point; outside it, toward the point at `min(LOIT_SPEED_GAIN (d - LOIT_RADIUS),
//!   speed)`.

use flowguide_core::frames::Ned;

/// Loiter speed per metre beyond LOIT_RADIUS (1/s), ArduPilot's LOIT_SPEED_GAIN default.
pub const LOIT_SPEED_GAIN: f64 = 0.5;

/// What the autopilot steers by, one physics step at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Steer {
    /// No thrust: the boat drifts.
    Idle,
    /// This velocity through the water (m/s), as a velocity setpoint asks.
    Velocity(Ned),
    /// Along the leg to its point at the speed in force ([`toward`]).
    Goto(Leg),
    /// Station at this point ([`loiter`]).
    Loiter(Ned),
}

impl Steer {
    /// The velocity through the water (m/s) for a boat at `pos`.
    pub fn velocity(self, pos: Ned, speed: f64, loit_radius_m: f64) -> Ned {
        match self {
            Steer::Idle => Ned {
                north: 0.0,
                east: 0.0,
            },
            Steer::Velocity(v) => v,
            Steer::Goto(leg) => toward(pos, leg.dest, speed),
            Steer::Loiter(at) => loiter(pos, at, loit_radius_m, speed),
        }
    }

    /// The point steered to, if any (what POSITION_TARGET_GLOBAL_INT reports).
    pub fn destination(self) -> Option<Ned> {
        match self {
            Steer::Goto(leg) => Some(leg.dest),
            Steer::Loiter(at) => Some(at),
            Steer::Idle | Steer::Velocity(_) => None,
        }
    }
}

/// A leg: from where it began to its point (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg {
    pub origin: Ned,
    pub dest: Ned,
}

/// Distance between two points (m).
pub fn distance(a: Ned, b: Ned) -> f64 {
    (b.north - a.north).hypot(b.east - a.east)
}

/// Bearing from `a` to `b` (degrees clockwise from north, 0 to 360).
pub fn bearing_deg(a: Ned, b: Ned) -> f64 {
    (b.east - a.east)
        .atan2(b.north - a.north)
        .to_degrees()
        .rem_euclid(360.0)
}

/// The velocity (m/s) that goes straight from `pos` to `dest` at `speed`; zero at the point.
pub fn toward(pos: Ned, dest: Ned, speed: f64) -> Ned {
    let d = distance(pos, dest);
    if d < 1e-9 {
        return Ned {
            north: 0.0,
            east: 0.0,
        };
    }
    Ned {
        north: speed * (dest.north - pos.north) / d,
        east: speed * (dest.east - pos.east) / d,
    }
}

/// Whether the leg is done at `pos`: within `radius_m` of its point or past its finish line.
pub fn reached(pos: Ned, leg: Leg, radius_m: f64) -> bool {
    if distance(pos, leg.dest) <= radius_m {
        return true;
    }
    let (ln, le) = (
        leg.dest.north - leg.origin.north,
        leg.dest.east - leg.origin.east,
    );
    if ln == 0.0 && le == 0.0 {
        return false;
    }
    (pos.north - leg.dest.north) * ln + (pos.east - leg.dest.east) * le >= 0.0
}

/// Signed distance (m) of `pos` from the leg's line, positive to the right of the track.
pub fn crosstrack(pos: Ned, leg: Leg) -> f64 {
    let (ln, le) = (
        leg.dest.north - leg.origin.north,
        leg.dest.east - leg.origin.east,
    );
    let l = ln.hypot(le);
    if l == 0.0 {
        return 0.0;
    }
    ((pos.east - leg.origin.east) * ln - (pos.north - leg.origin.north) * le) / l
}

/// The velocity (m/s) that keeps station at `target`.
pub fn loiter(pos: Ned, target: Ned, loit_radius_m: f64, speed: f64) -> Ned {
    let d = distance(pos, target);
    let v = (LOIT_SPEED_GAIN * (d - loit_radius_m)).clamp(0.0, speed);
    toward(pos, target, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ned(north: f64, east: f64) -> Ned {
        Ned { north, east }
    }

    const EPS: f64 = 1e-12;

    #[test]
    fn toward_a_point_at_the_speed() {
        let v = toward(ned(0.0, 0.0), ned(3.0, 4.0), 0.5);
        assert!((v.north - 0.3).abs() < EPS && (v.east - 0.4).abs() < EPS);
        assert_eq!(toward(ned(1.0, 1.0), ned(1.0, 1.0), 0.5), ned(0.0, 0.0));
        assert!((bearing_deg(ned(0.0, 0.0), ned(0.0, -1.0)) - 270.0).abs() < EPS);
    }

    #[test]
    fn reached_within_the_radius_or_past_the_finish_line() {
        let leg = Leg {
            origin: ned(0.0, 0.0),
            dest: ned(100.0, 0.0),
        };
        assert!(!reached(ned(90.0, 0.0), leg, 5.0));
        assert!(reached(ned(96.0, 0.0), leg, 5.0));
        // Swept 30 m sideways but beyond the point: past the line.
        assert!(reached(ned(100.5, 30.0), leg, 5.0));
        assert!(!reached(ned(99.5, 30.0), leg, 5.0));
        assert!((crosstrack(ned(50.0, 3.0), leg) - 3.0).abs() < EPS);
    }

    #[test]
    fn loiter_rests_inside_its_radius_and_ramps_outside() {
        let t = ned(0.0, 0.0);
        assert_eq!(loiter(ned(1.5, 0.0), t, 2.0, 0.125), ned(0.0, 0.0));
        let v = loiter(ned(2.1, 0.0), t, 2.0, 0.125);
        assert!((v.north + 0.05).abs() < 1e-9, "{v:?}");
        let v = loiter(ned(0.0, 50.0), t, 2.0, 0.125);
        assert!((v.east + 0.125).abs() < EPS, "{v:?}");
    }
}
