//! Telemetry rates, one table per link, as ArduPilot keeps them: a ground station that turns a
//! message down or off on its link changes nothing on the companion's.
//!
//! Each streamed message belongs to a group (ArduPilot's SRn_ parameters, n the link) or
//! stands alone:
//!
//! | group (SRn_) | MAV_DATA_STREAM | messages | default |
//! |---|---|---|---|
//! | EXT_STAT | 2 | SYS_STATUS, GPS_RAW_INT, MISSION_CURRENT, NAV_CONTROLLER_OUTPUT, POSITION_TARGET_GLOBAL_INT | `vehicle.stream_rate_hz` |
//! | POSITION | 6 | GLOBAL_POSITION_INT, LOCAL_POSITION_NED | `vehicle.position_rate_hz` |
//! | EXTRA1 | 10 | ATTITUDE | `vehicle.stream_rate_hz` |
//! | EXTRA2 | 11 | VFR_HUD | `vehicle.stream_rate_hz` |
//! | EXTRA3 | 12 | SYSTEM_TIME, BATTERY_STATUS, EKF_STATUS_REPORT | `vehicle.stream_rate_hz` |
//! | - | - | HEARTBEAT | 1 Hz |
//! | - | - | NAMED_VALUE_FLOAT (ENERGY, FLOW_N, FLOW_E, SP_LAG) | `vehicle.named_value_rate_hz` |
//! | - | - | POSITION_TARGET_LOCAL_NED (the thrust in force) | 1 Hz |
//! | - | - | HOME_POSITION, GPS_GLOBAL_ORIGIN | 0.2 Hz |
//! | - | - | EXTENDED_SYS_STATE, AUTOPILOT_VERSION | off |
//!
//! A group's rate (Hz; SRn_<GROUP>, or REQUEST_DATA_STREAM on that link: stream 0 sets every
//! group) resets the intervals of its messages on that link; SET_MESSAGE_INTERVAL sets one
//! message's on the link it came in on (µs; -1 off, 0 back to its default, below 1 ms is 1 ms,
//! above 60 s is 60 s). Intervals are vehicle time. A message falls due on exact multiples of
//! its interval (a 5 Hz report on every 0.2 s of vehicle time); at boot everything is due
//! at once. With intermittent position fixes ([`crate::sensing`]) the messages carrying a fix
//! are also due at each fix, on every link where they are not off.

use std::collections::BTreeMap;

use crate::config::VehicleSettings;

/// A telemetry group (ArduPilot's stream).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    ExtStat,
    Position,
    Extra1,
    Extra2,
    Extra3,
}

impl Group {
    pub const ALL: [Group; 5] = [
        Group::ExtStat,
        Group::Position,
        Group::Extra1,
        Group::Extra2,
        Group::Extra3,
    ];

    /// The SRn_ parameter's suffix.
    pub fn param_suffix(self) -> &'static str {
        match self {
            Group::ExtStat => "EXT_STAT",
            Group::Position => "POSITION",
            Group::Extra1 => "EXTRA1",
            Group::Extra2 => "EXTRA2",
            Group::Extra3 => "EXTRA3",
        }
    }

    /// The MAV_DATA_STREAM number REQUEST_DATA_STREAM names it by.
    pub fn stream_id(self) -> u8 {
        match self {
            Group::ExtStat => 2,
            Group::Position => 6,
            Group::Extra1 => 10,
            Group::Extra2 => 11,
            Group::Extra3 => 12,
        }
    }

    fn index(self) -> usize {
        Group::ALL.iter().position(|&g| g == self).expect("listed")
    }
}

/// Message ids streamed, with their group (or their own default rate, Hz; 0 = off).
const CATALOG: &[(u32, Rate)] = &[
    (0, Rate::Fixed(1.0)),           // HEARTBEAT
    (1, Rate::In(Group::ExtStat)),   // SYS_STATUS
    (24, Rate::In(Group::ExtStat)),  // GPS_RAW_INT
    (42, Rate::In(Group::ExtStat)),  // MISSION_CURRENT
    (62, Rate::In(Group::ExtStat)),  // NAV_CONTROLLER_OUTPUT
    (87, Rate::In(Group::ExtStat)),  // POSITION_TARGET_GLOBAL_INT
    (33, Rate::In(Group::Position)), // GLOBAL_POSITION_INT
    (32, Rate::In(Group::Position)), // LOCAL_POSITION_NED
    (30, Rate::In(Group::Extra1)),   // ATTITUDE
    (74, Rate::In(Group::Extra2)),   // VFR_HUD
    (2, Rate::In(Group::Extra3)),    // SYSTEM_TIME
    (147, Rate::In(Group::Extra3)),  // BATTERY_STATUS
    (193, Rate::In(Group::Extra3)),  // EKF_STATUS_REPORT
    (251, Rate::NamedValues),        // NAMED_VALUE_FLOAT
    (85, Rate::Fixed(1.0)),          // POSITION_TARGET_LOCAL_NED
    (242, Rate::Fixed(0.2)),         // HOME_POSITION
    (49, Rate::Fixed(0.2)),          // GPS_GLOBAL_ORIGIN
    (245, Rate::Fixed(0.0)),         // EXTENDED_SYS_STATE
    (148, Rate::Fixed(0.0)),         // AUTOPILOT_VERSION
];

#[derive(Debug, Clone, Copy, PartialEq)]
enum Rate {
    In(Group),
    Fixed(f64),
    NamedValues,
}

/// Longest interval SET_MESSAGE_INTERVAL sets (µs).
pub const MAX_INTERVAL_US: u64 = 60_000_000;
/// Shortest (µs).
pub const MIN_INTERVAL_US: u64 = 1_000;

/// The interval of a rate (µs), `None` for 0 Hz (off).
pub fn interval_of_hz(hz: f64) -> Option<u64> {
    (hz > 0.0).then(|| ((1e6 / hz).round() as u64).clamp(MIN_INTERVAL_US, MAX_INTERVAL_US))
}

/// Whether `id` is a message the vehicle streams (and SET_MESSAGE_INTERVAL may set).
pub fn is_streamed(id: u32) -> bool {
    CATALOG.iter().any(|(m, _)| *m == id)
}

/// The group of a message id, if it is in one.
pub fn group(id: u32) -> Option<Group> {
    CATALOG.iter().find_map(|(m, r)| match r {
        Rate::In(g) if *m == id => Some(*g),
        _ => None,
    })
}

/// The rate table of one link.
#[derive(Debug, Clone)]
pub struct LinkStreams {
    group_hz: [f64; 5],
    /// SET_MESSAGE_INTERVAL settings: `None` off.
    overrides: BTreeMap<u32, Option<u64>>,
    next_due_us: BTreeMap<u32, u64>,
    named_value_hz: f64,
}

impl LinkStreams {
    /// The default table, everything due at boot.
    pub fn new(s: &VehicleSettings) -> Self {
        let mut group_hz = [s.stream_rate_hz; 5];
        group_hz[Group::Position.index()] = s.position_rate_hz;
        let mut l = Self {
            group_hz,
            overrides: BTreeMap::new(),
            next_due_us: BTreeMap::new(),
            named_value_hz: s.named_value_rate_hz,
        };
        for &(id, _) in CATALOG {
            if l.interval_us(id).is_some() {
                l.next_due_us.insert(id, 0);
            }
        }
        l
    }

    fn default_interval_us(&self, id: u32) -> Option<u64> {
        match CATALOG.iter().find(|(m, _)| *m == id)?.1 {
            Rate::In(g) => interval_of_hz(self.group_hz[g.index()]),
            Rate::Fixed(hz) => interval_of_hz(hz),
            Rate::NamedValues => interval_of_hz(self.named_value_hz),
        }
    }

    /// The interval in force for `id` (µs), `None` if it is off or not streamed.
    pub fn interval_us(&self, id: u32) -> Option<u64> {
        match self.overrides.get(&id) {
            Some(iv) => *iv,
            None => self.default_interval_us(id),
        }
    }

    /// A group's rate (Hz).
    pub fn group_hz(&self, g: Group) -> f64 {
        self.group_hz[g.index()]
    }

    fn reschedule(&mut self, id: u32, tau_us: u64) {
        match self.interval_us(id) {
            Some(iv) => {
                self.next_due_us.insert(id, (tau_us / iv + 1) * iv);
            }
            None => {
                self.next_due_us.remove(&id);
            }
        }
    }

    /// Sets a group's rate (Hz, 0 off); its messages' own intervals are dropped.
    pub fn set_group(&mut self, g: Group, hz: f64, tau_us: u64) {
        self.group_hz[g.index()] = hz;
        for &(id, r) in CATALOG {
            if r == Rate::In(g) {
                self.overrides.remove(&id);
                self.reschedule(id, tau_us);
            }
        }
    }

    /// SET_MESSAGE_INTERVAL's `interval_us` for `id`: -1 off, 0 the default, else µs (clamped
    /// to [1 ms, 60 s]). `false` if `id` is not streamed or the value is not a number.
    pub fn set_interval(&mut self, id: u32, interval_us: f64, tau_us: u64) -> bool {
        if !is_streamed(id) || !interval_us.is_finite() {
            return false;
        }
        if interval_us == 0.0 {
            self.overrides.remove(&id);
        } else if interval_us < 0.0 {
            self.overrides.insert(id, None);
        } else {
            let iv = (interval_us.round() as u64).clamp(MIN_INTERVAL_US, MAX_INTERVAL_US);
            self.overrides.insert(id, Some(iv));
        }
        self.reschedule(id, tau_us);
        true
    }

    /// Makes those of `ids` this link streams (not off) due at `tau_us` (a position fix that
    /// goes out when it is taken, [`crate::sensing`]); their schedule goes on after.
    pub fn due_now(&mut self, ids: &[u32], tau_us: u64) {
        for &id in ids {
            if self.interval_us(id).is_some() {
                self.next_due_us.insert(id, tau_us);
            }
        }
    }

    /// The messages due at `tau_us`, each rescheduled to the next multiple of its interval.
    pub fn take_due(&mut self, tau_us: u64) -> Vec<u32> {
        let due: Vec<u32> = self
            .next_due_us
            .iter()
            .filter(|(_, &t)| t <= tau_us)
            .map(|(&id, _)| id)
            .collect();
        for &id in &due {
            self.reschedule(id, tau_us);
        }
        due
    }
}

/// REQUEST_DATA_STREAM's stream number as the groups it sets (0 = all of them).
pub fn groups_of_stream(stream_id: u8) -> Vec<Group> {
    if stream_id == 0 {
        return Group::ALL.to_vec();
    }
    Group::ALL
        .into_iter()
        .filter(|g| g.stream_id() == stream_id)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> LinkStreams {
        LinkStreams::new(&VehicleSettings::default())
    }

    #[test]
    fn defaults_groups_and_overrides() {
        let mut l = table();
        assert_eq!(l.interval_us(32), Some(200_000));
        assert_eq!(l.interval_us(1), Some(1_000_000));
        assert_eq!(l.interval_us(245), None);
        assert!(l.take_due(0).contains(&0), "everything at boot");
        // A message turned off, then a group rate that brings it back.
        assert!(l.set_interval(32, -1.0, 0));
        assert_eq!(l.interval_us(32), None);
        l.set_group(Group::Position, 4.0, 0);
        assert_eq!(l.interval_us(32), Some(250_000));
        assert!(l.set_interval(245, 1e6, 0));
        assert_eq!(l.interval_us(245), Some(1_000_000));
        assert!(l.set_interval(33, 10.0, 0));
        assert_eq!(l.interval_us(33), Some(MIN_INTERVAL_US));
        assert!(!l.set_interval(9999, 1e6, 0));
        assert_eq!(groups_of_stream(0).len(), 5);
        assert_eq!(groups_of_stream(6), vec![Group::Position]);
        assert!(groups_of_stream(3).is_empty());
    }

    #[test]
    fn due_on_exact_multiples() {
        let mut l = table();
        l.take_due(0);
        assert!(!l.take_due(199_999).contains(&32));
        assert!(l.take_due(200_000).contains(&32));
        assert!(l.take_due(450_000).contains(&32));
        assert!(!l.take_due(599_999).contains(&32));
        assert!(l.take_due(600_000).contains(&32));
    }

    #[test]
    fn a_message_made_due_goes_now_then_keeps_its_schedule_unless_off() {
        let mut l = table();
        l.take_due(0);
        assert!(l.set_interval(33, -1.0, 0));
        l.due_now(&[24, 32, 33], 130_000);
        let due = l.take_due(130_000);
        assert!(due.contains(&24) && due.contains(&32), "{due:?}");
        assert!(!due.contains(&33), "off stays off");
        assert!(l.take_due(200_000).contains(&32), "back on its schedule");
    }
}
