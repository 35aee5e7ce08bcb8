//! The process's monotonic clock, for the edges (solve times, protocol timeouts). The core
//! never reads it; it takes a [`Clock`] argument.

use std::time::Instant;

use crate::mpc::Clock;

/// Seconds since this clock was made.
pub struct WallClock(Instant);

impl WallClock {
    pub fn new() -> Self {
        Self(Instant::now())
    }
}

impl Default for WallClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for WallClock {
    fn now_s(&self) -> f64 {
        self.0.elapsed().as_secs_f64()
    }
}
