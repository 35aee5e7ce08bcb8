//! MAVLink routing, as an autopilot does it: on the header and the target fields alone.
//!
//! Every link learns which (system, component) pairs it has heard from. A frame's [`Target`]
//! comes from its target fields (read raw, [`crate::codec::RawFrame::target`], so a payload
//! the dialect cannot decode routes all the same); frames without target fields, and frames
//! of a message id the dialect does not define, are broadcasts. A frame is for this node when
//! its target system is 0 or this system, and its target component is 0 or this component.
//! It is forwarded
//!
//! * if it is a broadcast (target system 0): to every link but the one it came in on;
//! * if it targets system `s`, component 0: to every other link on which system `s` was heard;
//! * if it targets (`s`, `c`): to the other link on which (`s`, `c`) was heard, if any.
//!
//! Frames are forwarded byte for byte (sequence and signature untouched).

use std::collections::HashMap;

use crate::dialect::MavMessage;
use mavlink::Message;

/// Where a frame is addressed; 0 means any system / any component.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Target {
    pub system: u8,
    pub component: u8,
}

impl Target {
    /// Everyone.
    pub const BROADCAST: Target = Target {
        system: 0,
        component: 0,
    };

    /// The target of a decoded message.
    pub fn of(msg: &MavMessage) -> Self {
        Target {
            system: msg.target_system_id().unwrap_or(0),
            component: msg.target_component_id().unwrap_or(0),
        }
    }

    /// Whether (`sys`, `comp`) is addressed (or everyone is).
    pub fn includes(self, sys: u8, comp: u8) -> bool {
        (self.system == 0 || self.system == sys) && (self.component == 0 || self.component == comp)
    }
}

/// Which link each (system, component) was last heard on.
#[derive(Debug, Default, Clone)]
pub struct Routes {
    seen: HashMap<(u8, u8), usize>,
}

impl Routes {
    /// Records that (`sys`, `comp`) was heard on `link`.
    pub fn learn(&mut self, link: usize, sys: u8, comp: u8) {
        self.seen.insert((sys, comp), link);
    }

    /// The links other than `from` to forward a frame addressed to `to` to, out of `n_links`.
    pub fn forward_to(&self, from: usize, to: Target, n_links: usize) -> Vec<usize> {
        if to.system == 0 {
            return (0..n_links).filter(|&l| l != from).collect();
        }
        let mut out: Vec<usize> = self
            .seen
            .iter()
            .filter(|(&(s, c), &l)| {
                s == to.system && (to.component == 0 || c == to.component) && l != from
            })
            .map(|(_, &l)| l)
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// Whether `msg` is addressed to (`sys`, `comp`) (or broadcast).
pub fn is_for(msg: &MavMessage, sys: u8, comp: u8) -> bool {
    Target::of(msg).includes(sys, comp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dialect::{PARAM_REQUEST_LIST_DATA, SYSTEM_TIME_DATA};

    fn param_list(ts: u8, tc: u8) -> MavMessage {
        MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: ts,
            target_component: tc,
        })
    }

    #[test]
    fn broadcast_targeted_and_unknown() {
        let mut r = Routes::default();
        r.learn(2, 1, 191); // companion on link 2
        r.learn(0, 255, 190); // GCS on link 0
        let untargeted = MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA::default());
        let to = |m: &MavMessage| Target::of(m);
        assert_eq!(r.forward_to(0, to(&untargeted), 3), vec![1, 2]);
        assert_eq!(r.forward_to(0, to(&param_list(0, 0)), 3), vec![1, 2]);
        assert_eq!(r.forward_to(0, to(&param_list(1, 191)), 3), vec![2]);
        assert_eq!(r.forward_to(0, to(&param_list(1, 0)), 3), vec![2]);
        // Never back where it came from; nowhere if the target was never heard.
        assert!(r.forward_to(2, to(&param_list(1, 191)), 3).is_empty());
        assert!(r.forward_to(0, to(&param_list(7, 1)), 3).is_empty());
        assert!(is_for(&param_list(1, 0), 1, 1));
        assert!(is_for(&param_list(0, 0), 1, 1));
        assert!(!is_for(&param_list(1, 191), 1, 1));
        assert!(is_for(&untargeted, 1, 1));
    }
}
