//! Planning on the guidance's own schedule when position reports come slowly.
//!
//! The guidance plans on LOCAL_POSITION_NED reports, which it asks for at
//! `guidance.report_rate_hz` on its own link ([`crate::rates`]). When they come slower than
//! the MPC step (a link that drops them, a vehicle that cannot keep the rate, a rate someone
//! turned down), the steps still fall due on the vehicle's clock, and the vehicle still needs
//! a setpoint more often than its timeout (ArduPilot's GUID_TIMEOUT, 3 s).
//!
//! **The vehicle's clock between reports.** `tau(w) = tau_k + r (w - w_k)`: `tau_k` the last
//! report's `time_boot_ms` (vehicle s), `w_k` the wall time it was heard, `r` the rate of the
//! vehicle's clock against the wall (1 on a real vehicle, the speedup in SITL) estimated over
//! the reports of the last [`RATE_WINDOW_S`] wall seconds, `r = (tau_k - tau_j) / (w_k - w_j)`
//! with `j` the oldest of them. No estimate until they span [`RATE_MIN_SPAN_S`] of wall time;
//! the samples are forgotten when the vehicle's clock goes back (a reboot).
//!
//! **A step without its report.** A step is planned from a prediction when the estimated
//! clock is past its due time by [`LATE_PERIODS`] report periods *and* no report has come for
//! [`LATE_WALL_S`] wall seconds (so a busy host that has reports queued does not predict).
//! When the reports are *sparse* by nature (the last two came more than an MPC step apart,
//! as the fixes of a glider that surfaces every few steps), queued reports cannot explain the
//! gap and the wall wait is at most those report periods of vehicle time,
//! `min(LATE_WALL_S, LATE_PERIODS / (report_hz r))`: at a speedup of 100, 0.3 wall s would be
//! 30 vehicle s, four MPC steps of the default frames.
//! The state is predicted from the *anchor* (the last report, or the last prediction a plan
//! was made from) with the setpoint in force, in the forecast plus the correction's estimate,
//! integrated by the core's one step (`mpc.model_substeps`): `x(tau) = Phi(x_a, u, t_a,
//! t(tau) - t_a)` in model units (times through [`flowguide_core::frames`]). The setpoint is
//! stamped with the predicted `time_boot_ms`. The setpoint in force before a solve's answer
//! came back is taken as held since the anchor (the error is the solve time's worth of drift).
//! A step planned so restarts the correction's observation ([`crate::correct`]): the thrust
//! changed within its span, so while reports stay slower than the step the estimate holds.
//!
//! **Limits.** Predictions run at most `guidance.predict_max_s` vehicle seconds past the last
//! report; after that the guidance stops the thrust (a zero setpoint) and says so, until a
//! report comes. With fixes every `F` vehicle seconds `predict_max_s` must exceed `F` (else the
//! thrust stops before every fix); above `2 F` one lost fix report does not stop it either.
//! Nothing is predicted while the vehicle's heartbeat is lost. Between reports the setpoint in
//! force is re-sent every [`RESEND_S`] vehicle seconds; the runner's timer ticks every
//! [`Pace::timer_period_s`] wall seconds so that it can, whatever the speedup.

use std::collections::VecDeque;

use flowguide_core::flow::Vec2;

/// Wall seconds of reports the clock rate is estimated over.
pub const RATE_WINDOW_S: f64 = 10.0;
/// Wall seconds the reports must span before the rate is trusted.
pub const RATE_MIN_SPAN_S: f64 = 1.0;
/// Report periods (of `guidance.report_rate_hz`) past a due step before it is planned from a
/// prediction.
pub const LATE_PERIODS: f64 = 2.0;
/// Wall seconds without a report before a step is planned from a prediction.
pub const LATE_WALL_S: f64 = 0.3;
/// Vehicle seconds between re-sends of the setpoint in force when no report carries one.
pub const RESEND_S: f64 = 1.0;
/// Longest wall period of the runner's timer (s).
pub const TIMER_MAX_S: f64 = 0.1;
/// Shortest wall period of the runner's timer (s).
pub const TIMER_MIN_S: f64 = 0.005;
/// Timer ticks per [`RESEND_S`] of vehicle time (within the bounds above).
pub const TICKS_PER_RESEND: f64 = 4.0;

/// A state the guidance knows or predicted, at vehicle time `tau` (s); `pos` is model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    pub pos: Vec2,
    pub tau: f64,
}

/// The vehicle's clock as estimated between reports, and the anchor of the next prediction.
#[derive(Debug, Default)]
pub struct Pace {
    /// (vehicle s, wall s) of the reports of the last [`RATE_WINDOW_S`].
    samples: VecDeque<(f64, f64)>,
    /// The last report: vehicle s, wall s.
    last_report: Option<(f64, f64)>,
    /// Vehicle seconds between the last two reports.
    last_gap_s: Option<f64>,
    anchor: Option<Anchor>,
    /// Vehicle s the setpoint was last sent.
    last_sent_tau: f64,
    /// Predictions ran out (`predict_max_s`): the thrust is stopped until a report comes.
    stopped: bool,
}

/// What the pace says at a timer tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tick {
    /// Nothing to do.
    Wait,
    /// Re-send the setpoint in force, stamped at vehicle time `tau`.
    Resend { tau: f64 },
    /// Plan the step due from a prediction at vehicle time `tau`, from `anchor`.
    Predict { tau: f64, anchor: Anchor },
    /// Predictions ran out at vehicle time `tau`: stop the thrust (once).
    Stop { tau: f64 },
}

impl Pace {
    /// A report of the vehicle at `pos` (model) at vehicle time `tau`, heard at wall `now`.
    pub fn on_report(&mut self, pos: Vec2, tau: f64, now: f64) {
        if self.samples.back().is_some_and(|&(t, _)| tau < t) {
            self.forget();
        }
        self.samples.push_back((tau, now));
        while self
            .samples
            .front()
            .is_some_and(|&(_, w)| now - w > RATE_WINDOW_S)
            && self.samples.len() > 2
        {
            self.samples.pop_front();
        }
        self.last_gap_s = self.last_report.map(|(t, _)| tau - t);
        self.last_report = Some((tau, now));
        if pos.iter().all(|v| v.is_finite()) {
            self.anchor = Some(Anchor { pos, tau });
        }
        self.stopped = false;
    }

    /// Forgets the clock and the anchor (a reboot, streaming stopped).
    pub fn forget(&mut self) {
        *self = Self::default();
    }

    /// The setpoint was sent at vehicle time `tau`.
    pub fn sent(&mut self, tau: f64) {
        self.last_sent_tau = tau;
    }

    /// A plan was made from the prediction `anchor`.
    pub fn planned_from(&mut self, anchor: Anchor) {
        self.anchor = Some(anchor);
    }

    /// The vehicle's clock against the wall, if the reports span enough to tell.
    pub fn rate(&self) -> Option<f64> {
        let (&(t0, w0), &(t1, w1)) = (self.samples.front()?, self.samples.back()?);
        (w1 - w0 >= RATE_MIN_SPAN_S && t1 > t0).then(|| (t1 - t0) / (w1 - w0))
    }

    /// The vehicle time (s) at wall time `now`, estimated from the last report.
    pub fn tau_at(&self, now: f64) -> Option<f64> {
        let (tau, w) = self.last_report?;
        Some(tau + self.rate()? * (now - w).max(0.0))
    }

    /// The wall period (s) the runner's timer should tick at: [`TICKS_PER_RESEND`] ticks per
    /// [`RESEND_S`] of vehicle time at the clock's rate, within [`TIMER_MIN_S`],
    /// [`TIMER_MAX_S`] (the longest until the rate is known).
    pub fn timer_period_s(&self) -> f64 {
        match self.rate() {
            Some(r) => (RESEND_S / (TICKS_PER_RESEND * r)).clamp(TIMER_MIN_S, TIMER_MAX_S),
            None => TIMER_MAX_S,
        }
    }

    /// What to do at wall time `now`, streaming, with the next step due at vehicle time
    /// `due` (if the schedule has one and is free to solve), reports asked at `report_hz`,
    /// predictions allowed `predict_max_s` past the last report, and MPC steps `step_s`
    /// vehicle seconds apart (reports farther apart are sparse).
    pub fn on_timer(
        &mut self,
        now: f64,
        due: Option<f64>,
        report_hz: f64,
        predict_max_s: f64,
        step_s: f64,
    ) -> Tick {
        let (Some(tau), Some((report_tau, report_wall))) = (self.tau_at(now), self.last_report)
        else {
            return Tick::Wait;
        };
        if tau - report_tau > predict_max_s {
            if std::mem::replace(&mut self.stopped, true) {
                return Tick::Wait;
            }
            return Tick::Stop { tau };
        }
        let late_s = LATE_PERIODS / report_hz;
        let wall_wait = match (self.last_gap_s, self.rate()) {
            (Some(gap), Some(r)) if gap > step_s => LATE_WALL_S.min(late_s / r),
            _ => LATE_WALL_S,
        };
        let late = due.is_some_and(|d| tau >= d + late_s) && now - report_wall >= wall_wait;
        match self.anchor {
            Some(anchor) if late && !self.stopped => Tick::Predict { tau, anchor },
            _ if !self.stopped && tau - self.last_sent_tau >= RESEND_S => Tick::Resend { tau },
            _ => Tick::Wait,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reports at speedup 10: 1 vehicle s every 0.1 wall s.
    fn at_speedup_10(p: &mut Pace, from_tau: f64, n: usize) {
        for k in 0..n {
            let tau = from_tau + k as f64;
            p.on_report([0.5, 0.5], tau, tau / 10.0);
        }
    }

    #[test]
    fn the_clock_rate_is_learned_from_the_reports_and_forgotten_at_a_reboot() {
        let mut p = Pace::default();
        at_speedup_10(&mut p, 0.0, 5);
        assert_eq!(p.rate(), None, "0.4 s of wall time is too short to tell");
        at_speedup_10(&mut p, 5.0, 20);
        assert!((p.rate().unwrap() - 10.0).abs() < 1e-9);
        // 0.5 wall s after the report at 24 s: 29 vehicle s.
        assert!((p.tau_at(2.9).unwrap() - 29.0).abs() < 1e-9);
        p.on_report([0.5, 0.5], 3.0, 3.0);
        assert_eq!(p.rate(), None, "the clock went back: start again");
    }

    #[test]
    fn a_late_step_is_predicted_a_quiet_one_resent_and_a_long_silence_stops() {
        let mut p = Pace::default();
        at_speedup_10(&mut p, 0.0, 21); // last report: 20 s at wall 2.0
        p.sent(20.0);
        // Due at 24 s; at 5 Hz a report is 2 periods (0.4 s) late at 24.4 s. At 24.1 s it is
        // not late yet, but the setpoint is 4.1 s old: re-sent.
        assert!(matches!(
            p.on_timer(2.41, Some(24.0), 5.0, 60.0, 8.0),
            Tick::Resend { .. }
        ));
        p.sent(24.1);
        assert_eq!(p.on_timer(2.42, Some(24.0), 5.0, 60.0, 8.0), Tick::Wait);
        match p.on_timer(2.45, Some(24.0), 5.0, 60.0, 8.0) {
            Tick::Predict { tau, anchor } => {
                assert!((tau - 24.5).abs() < 1e-9);
                assert_eq!(anchor.tau, 20.0);
            }
            t => panic!("{t:?}"),
        }
        assert!(matches!(
            p.on_timer(8.1, Some(90.0), 5.0, 60.0, 8.0),
            Tick::Stop { .. }
        ));
        assert_eq!(p.on_timer(8.2, Some(90.0), 5.0, 60.0, 8.0), Tick::Wait);
        p.on_report([0.5, 0.5], 82.0, 8.2);
        assert!(matches!(
            p.on_timer(8.3, None, 5.0, 60.0, 8.0),
            Tick::Resend { .. }
        ));
    }

    #[test]
    fn sparse_reports_are_predicted_over_within_report_periods_and_the_timer_follows_the_speedup() {
        let mut p = Pace::default();
        assert_eq!(p.timer_period_s(), TIMER_MAX_S, "rate unknown");
        // Fixes every 80 vehicle s at speedup 100 (0.8 wall s apart).
        for k in 0..4 {
            let tau = 80.0 * k as f64;
            p.on_report([0.5, 0.5], tau, tau / 100.0);
        }
        assert_eq!(p.timer_period_s(), TIMER_MIN_S.max(1.0 / (4.0 * 100.0)));
        p.sent(240.0);
        // Due at 248 s; 0.4 s late at 248.4 s, 0.0084 wall s after the fix: past the sparse
        // wait (0.4 / 100 = 0.004 wall s), far inside LATE_WALL_S.
        match p.on_timer(2.4841, Some(248.0), 5.0, 180.0, 8.0) {
            Tick::Predict { anchor, .. } => assert_eq!(anchor.tau, 240.0),
            t => panic!("{t:?}"),
        }
    }

    #[test]
    fn reports_on_time_but_queued_on_a_busy_host_are_not_predicted_over() {
        let mut p = Pace::default();
        at_speedup_10(&mut p, 0.0, 21);
        // 0.2 wall s after the last report the clock says 22 s, past 21.4: but the host may
        // have the report queued (less than LATE_WALL_S).
        assert!(!matches!(
            p.on_timer(2.2, Some(21.0), 5.0, 60.0, 8.0),
            Tick::Predict { .. }
        ));
    }
}
