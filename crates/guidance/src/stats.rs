//! The counters a guidance run reports (`guidance` in the run report).

/// Counters a run reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct GuidanceStats {
    pub solves: u64,
    pub missed_deadlines: u64,
    pub fallbacks: u64,
    pub setpoints_sent: u64,
    pub last_solve_ms: f64,
    pub max_solve_ms: f64,
    /// Times the vehicle's heartbeat was lost (and, if it came back, restored).
    pub link_losses: u64,
    /// Times the vehicle's clock went back (a reboot) and the guidance re-synchronised.
    pub clock_resets: u64,
    /// Writes refused because their sender is not a trusted ground station.
    pub untrusted_refused: u64,
    /// Writes refused because they were not signed, on a link that signs.
    pub unsigned_refused: u64,
    /// Reports and replies as the vehicle refused because they were not signed, on a link
    /// that signs (without `guidance.signing.accept_unsigned_vehicle`).
    pub unsigned_vehicle_refused: u64,
    /// Messages addressed to this component that it neither reads nor obeys, refused although
    /// their sender may write (a stranger's count as `untrusted_refused`).
    pub unlisted_refused: u64,
    /// MPC steps planned from a predicted state because no position report came for them
    /// ([`crate::pace`]).
    pub predicted_steps: u64,
    /// Times predictions ran out (`guidance.predict_max_s` without a position report) and
    /// the thrust was stopped.
    pub report_stops: u64,
    /// The on-line correction's estimate (model velocity) and counts, when it is on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub correction: Option<flowguide_core::estimate::CorrectionReport>,
}
