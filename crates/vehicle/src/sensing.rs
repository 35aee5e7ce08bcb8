//! The vehicle's position fixes (`[vehicle.sensing]`): the position its reports carry, with the
//! noise of a real receiver and, for a glider that only fixes when it surfaces, the gaps
//! between fixes. Pure: fixes fall on vehicle time and the noise comes from a seeded
//! generator, so a run is reproducible from its seed.
//!
//! **Fixes.** Fix `k` is taken at the first physics step at or after vehicle time `t_k = k F`
//! (`F = fix_interval_s`, from boot, `k = 0, 1, ...`: fix 0 at the first step); with `F = 0` every
//! physics step is a fix (a receiver that never loses the sky). Fix `k` carries one noise draw
//! `e_k = sigma (n_1, n_2)` in NED metres, `n_1, n_2` independent standard normals (Box-Muller on
//! [`SplitMix64`]), `sigma = noise_m` per horizontal axis. While fix `k` is current, a position
//! message reports `p(tau) + e_k`: the true position now plus that fix's draw, the same draw in
//! GPS_RAW_INT, GLOBAL_POSITION_INT and LOCAL_POSITION_NED and on every link (a receiver reports
//! one fix). Velocities are reported true (a receiver's Doppler velocity is far better than its
//! position).
//!
//! **Between fixes** (`F > 0`): fix `k` is current only at the physics step of `t_k`; at that
//! step the position messages go out on every link that streams them (whatever their own
//! schedule), and at any other step there is no fix: GPS_RAW_INT says NO_FIX without a
//! position, GLOBAL_POSITION_INT and LOCAL_POSITION_NED are not sent ([`crate::telemetry`]).
//!
//! With the defaults (`noise_m = 0`, `fix_interval_s = 0`) every report is the exact state,
//! bit for bit as without this module, and no draws are made.

use flowguide_core::frames::Ned;
use flowguide_core::random::SplitMix64;
pub use flowguide_vehicle_settings::SensingSettings;

/// The messages that carry a fix: GPS_RAW_INT, LOCAL_POSITION_NED, GLOBAL_POSITION_INT.
pub const FIX_MESSAGES: [u32; 3] = [24, 32, 33];

/// The receiver in action.
#[derive(Debug, Clone)]
pub struct Gps {
    exact: bool,
    noise_m: f64,
    /// Vehicle µs between fixes; 0 every step.
    interval_us: u64,
    rng: SplitMix64,
    /// The draw of the current fix (NED m); `None` between fixes.
    current: Option<Ned>,
    /// Vehicle µs of the next fix.
    next_us: u64,
    /// Fixes taken so far.
    pub taken: u64,
    /// Fixes that went out in at least one position message.
    pub sent: u64,
    /// Whether the current fix has been counted as sent.
    counted: bool,
}

impl Gps {
    pub fn new(s: &SensingSettings) -> Self {
        let mut g = Self {
            exact: s.exact(),
            noise_m: s.noise_m,
            interval_us: (s.fix_interval_s * 1e6).round() as u64,
            rng: SplitMix64(s.seed),
            current: None,
            next_us: 0,
            taken: 0,
            sent: 0,
            counted: false,
        };
        if g.interval_us == 0 {
            // A receiver that never loses the sky has its fix from boot.
            g.current = Some(g.draw());
        }
        g
    }

    /// Whether every report is the exact state (the defaults, [`SensingSettings::exact`]).
    pub fn exact(&self) -> bool {
        self.exact
    }

    /// Whether fixes are intermittent (the position messages are forced at each fix).
    pub fn intermittent(&self) -> bool {
        self.interval_us > 0
    }

    /// Vehicle time is now `tau_us` (after a physics step): takes the fix that falls due,
    /// or ends the current one. Returns whether a fix was taken.
    pub fn advance(&mut self, tau_us: u64) -> bool {
        if tau_us < self.next_us {
            if self.interval_us > 0 {
                self.current = None;
            }
            return false;
        }
        self.current = Some(self.draw());
        self.taken += 1;
        self.counted = false;
        // The next multiple of the interval; with none, the next step.
        self.next_us = match tau_us.checked_div(self.interval_us) {
            Some(k) => (k + 1) * self.interval_us,
            None => tau_us + 1,
        };
        true
    }

    fn draw(&mut self) -> Ned {
        if self.noise_m == 0.0 {
            return Ned {
                north: 0.0,
                east: 0.0,
            };
        }
        let (a, b) = self.rng.normal_pair();
        Ned {
            north: self.noise_m * a,
            east: self.noise_m * b,
        }
    }

    /// The position a message reports now, for the true position `truth`: `None` between
    /// fixes. With no noise it is `truth` itself (bit for bit).
    pub fn fix(&self, truth: Ned) -> Option<Ned> {
        let e = self.current?;
        if self.noise_m == 0.0 {
            return Some(truth);
        }
        Some(Ned {
            north: truth.north + e.north,
            east: truth.east + e.east,
        })
    }

    /// The fix's horizontal accuracy for GPS_RAW_INT.h_acc (mm), if noisy.
    pub fn h_acc_mm(&self) -> Option<u32> {
        (self.noise_m > 0.0).then(|| (self.noise_m * 1e3).round().min(u32::MAX as f64) as u32)
    }

    /// A position message carrying the current fix went out.
    pub fn note_sent(&mut self) {
        if self.current.is_some() && !std::mem::replace(&mut self.counted, true) {
            self.sent += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ORIGIN: Ned = Ned {
        north: 10.0,
        east: -3.0,
    };

    #[test]
    fn exact_by_default_every_step() {
        let mut g = Gps::new(&SensingSettings::default());
        for k in 1..100 {
            assert!(g.advance(k * 20_000));
            assert_eq!(g.fix(ORIGIN), Some(ORIGIN));
        }
        assert_eq!(g.h_acc_mm(), None);
    }

    #[test]
    fn intermittent_fixes_on_multiples_of_the_interval_one_draw_each() {
        let s = SensingSettings {
            noise_m: 1.0,
            fix_interval_s: 0.5,
            seed: 3,
        };
        let mut g = Gps::new(&s);
        assert_eq!(g.fix(ORIGIN), None, "no fix before the first step");
        let mut at = Vec::new();
        for k in 1..=100u64 {
            let tau = k * 20_000;
            let took = g.advance(tau);
            assert_eq!(took, g.fix(ORIGIN).is_some());
            if took {
                at.push(tau);
            }
        }
        assert_eq!(at, vec![20_000, 500_000, 1_000_000, 1_500_000, 2_000_000]);
        assert_eq!(g.taken, 5);
        let mut h = Gps::new(&s);
        let mut i = Gps::new(&s);
        h.advance(20_000);
        i.advance(20_000);
        let first = h.fix(ORIGIN);
        assert_eq!(i.fix(ORIGIN), first, "seeded");
        h.advance(500_000);
        assert_ne!(h.fix(ORIGIN), first, "a new draw per fix");
    }

    #[test]
    fn bad_settings_name_the_field() {
        let bad = |s: SensingSettings| s.validate().unwrap_err().field;
        assert_eq!(
            bad(SensingSettings {
                noise_m: -1.0,
                ..Default::default()
            }),
            "vehicle.sensing.noise_m"
        );
        assert_eq!(
            bad(SensingSettings {
                fix_interval_s: f64::NAN,
                ..Default::default()
            }),
            "vehicle.sensing.fix_interval_s"
        );
    }
}
