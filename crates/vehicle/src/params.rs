//! The vehicle's parameters (component 1), every one a REAL32 on the wire:
//!
//! | name | meaning | unit | default | settable |
//! |---|---|---|---|---|
//! | GUID_TIMEOUT | velocity setpoint timeout | vehicle s | 3 | (0, 3600] |
//! | SIM_SPEEDUP | vehicle time per wall time | - | config | read-only |
//! | SIM_UMAX_MS | thrust limit per axis, `umax L / T_s` | m/s | config | read-only |
//! | WP_SPEED | AUTO / GUIDED / RTL speed through the water | m/s | the thrust limit | (0, limit]: larger values are cut to the limit |
//! | WP_RADIUS | waypoint acceptance radius | m | 2 | (0, 10000] |
//! | LOIT_RADIUS | station-keeping dead band | m | 2 | [0, 10000] |
//! | MIS_DONE_BEHAVE | after the last item: 0 hold (drift), 1 loiter | - | 0 | 0 or 1 |
//! | SRn_EXT_STAT, SRn_POSITION, SRn_EXTRA1, SRn_EXTRA2, SRn_EXTRA3 | link n's group rates ([`crate::streams`]) | Hz | config | [0, 50] |
//!
//! In this order (the first three are the vehicle's oldest). Links are numbered as the runner
//! lists them: the ground-station links in order, then the
//! companion link. Values come from the config at each boot; they are not persisted.

use crate::config::MissionDone;
use crate::streams::{Group, LinkStreams};

/// The values behind the parameters (the SRn_ ones live in the link tables).
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    pub wp_speed_ms: f64,
    pub wp_radius_m: f64,
    pub loit_radius_m: f64,
    pub mission_done: MissionDone,
    pub guid_timeout_s: f64,
    pub speedup: f64,
    /// The thrust limit per axis (m/s); WP_SPEED never exceeds it.
    pub speed_limit_ms: f64,
}

/// One parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Id {
    WpSpeed,
    WpRadius,
    LoitRadius,
    MisDoneBehave,
    GuidTimeout,
    SimSpeedup,
    SimUmaxMs,
    /// Link `.0`'s rate of group `.1`.
    Sr(usize, Group),
}

/// Largest SRn_ rate (Hz), ArduPilot's range.
pub const MAX_STREAM_HZ: f64 = 50.0;

/// Every parameter of a vehicle with `links` links, in index order.
pub fn table(links: usize) -> Vec<Id> {
    let mut t = vec![
        Id::GuidTimeout,
        Id::SimSpeedup,
        Id::SimUmaxMs,
        Id::WpSpeed,
        Id::WpRadius,
        Id::LoitRadius,
        Id::MisDoneBehave,
    ];
    for l in 0..links {
        t.extend(Group::ALL.map(|g| Id::Sr(l, g)));
    }
    t
}

impl Id {
    /// The name on the wire.
    pub fn name(self) -> String {
        match self {
            Id::WpSpeed => "WP_SPEED".into(),
            Id::WpRadius => "WP_RADIUS".into(),
            Id::LoitRadius => "LOIT_RADIUS".into(),
            Id::MisDoneBehave => "MIS_DONE_BEHAVE".into(),
            Id::GuidTimeout => "GUID_TIMEOUT".into(),
            Id::SimSpeedup => "SIM_SPEEDUP".into(),
            Id::SimUmaxMs => "SIM_UMAX_MS".into(),
            Id::Sr(l, g) => format!("SR{l}_{}", g.param_suffix()),
        }
    }

    /// The value now.
    pub fn get(self, p: &Params, links: &[LinkStreams]) -> f64 {
        match self {
            Id::WpSpeed => p.wp_speed_ms,
            Id::WpRadius => p.wp_radius_m,
            Id::LoitRadius => p.loit_radius_m,
            Id::MisDoneBehave => match p.mission_done {
                MissionDone::Hold => 0.0,
                MissionDone::Loiter => 1.0,
            },
            Id::GuidTimeout => p.guid_timeout_s,
            Id::SimSpeedup => p.speedup,
            Id::SimUmaxMs => p.speed_limit_ms,
            Id::Sr(l, g) => links.get(l).map_or(0.0, |s| s.group_hz(g)),
        }
    }

    /// Sets the value (vehicle time `tau_us`, for the rate tables). `Ok(Some(note))` if it was
    /// taken but changed (cut to a limit); `Err(why)` if refused.
    pub fn set(
        self,
        v: f64,
        p: &mut Params,
        links: &mut [LinkStreams],
        tau_us: u64,
    ) -> Result<Option<String>, String> {
        let name = self.name();
        if !v.is_finite() {
            return Err(format!("{name} must be finite"));
        }
        let range = |lo: f64, lo_open: bool, hi: f64| {
            let low_ok = if lo_open { v > lo } else { v >= lo };
            if low_ok && v <= hi {
                Ok(())
            } else {
                let op = if lo_open { "(" } else { "[" };
                Err(format!("{name} must be in {op}{lo}, {hi}], got {v}"))
            }
        };
        match self {
            Id::WpSpeed => {
                range(0.0, true, f64::MAX)?;
                p.wp_speed_ms = v.min(p.speed_limit_ms);
                if v > p.speed_limit_ms {
                    return Ok(Some(format!(
                        "WP_SPEED cut to the thrust limit {:.3} m/s",
                        p.speed_limit_ms
                    )));
                }
            }
            Id::WpRadius => {
                range(0.0, true, 10_000.0)?;
                p.wp_radius_m = v;
            }
            Id::LoitRadius => {
                range(0.0, false, 10_000.0)?;
                p.loit_radius_m = v;
            }
            Id::MisDoneBehave => {
                p.mission_done = match v {
                    0.0 => MissionDone::Hold,
                    1.0 => MissionDone::Loiter,
                    _ => return Err(format!("{name} must be 0 (hold) or 1 (loiter), got {v}")),
                };
            }
            Id::GuidTimeout => {
                range(0.0, true, 3600.0)?;
                p.guid_timeout_s = v;
            }
            Id::SimSpeedup | Id::SimUmaxMs => return Err(format!("{name} is read-only")),
            Id::Sr(l, g) => {
                range(0.0, false, MAX_STREAM_HZ)?;
                if let Some(s) = links.get_mut(l) {
                    s.set_group(g, v, tau_us);
                }
            }
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::VehicleSettings;

    fn params() -> Params {
        Params {
            wp_speed_ms: 0.125,
            wp_radius_m: 2.0,
            loit_radius_m: 2.0,
            mission_done: MissionDone::Hold,
            guid_timeout_s: 3.0,
            speedup: 100.0,
            speed_limit_ms: 0.125,
        }
    }

    #[test]
    fn names_values_limits_and_refusals() {
        let t = table(2);
        assert_eq!(t.len(), 7 + 10);
        assert_eq!(t[7].name(), "SR0_EXT_STAT");
        assert_eq!(t[16].name(), "SR1_EXTRA3");
        let mut p = params();
        let mut links = vec![LinkStreams::new(&VehicleSettings::default()); 2];
        assert_eq!(Id::WpSpeed.set(0.1, &mut p, &mut links, 0), Ok(None));
        assert_eq!(p.wp_speed_ms, 0.1);
        assert!(Id::WpSpeed
            .set(2.0, &mut p, &mut links, 0)
            .unwrap()
            .is_some());
        assert_eq!(p.wp_speed_ms, 0.125);
        assert!(Id::WpSpeed.set(0.0, &mut p, &mut links, 0).is_err());
        assert!(Id::WpRadius.set(f64::NAN, &mut p, &mut links, 0).is_err());
        assert!(Id::SimSpeedup.set(1.0, &mut p, &mut links, 0).is_err());
        assert!(Id::MisDoneBehave.set(2.0, &mut p, &mut links, 0).is_err());
        assert_eq!(Id::MisDoneBehave.set(1.0, &mut p, &mut links, 0), Ok(None));
        assert_eq!(Id::MisDoneBehave.get(&p, &links), 1.0);
        // A link's group rate: that link only.
        Id::Sr(1, Group::Position)
            .set(2.0, &mut p, &mut links, 0)
            .unwrap();
        assert_eq!(links[1].interval_us(32), Some(500_000));
        assert_eq!(links[0].interval_us(32), Some(200_000));
        assert!(Id::Sr(0, Group::Position)
            .set(51.0, &mut p, &mut links, 0)
            .is_err());
    }
}
