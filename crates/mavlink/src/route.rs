//! MAVLink routing, as an autopilot does it.
//!
//! Every link learns which (system, component) pairs it has heard from. A message is for this
//! node when its target system is 0 (broadcast) or this system, and its target component is 0
//! or this component; messages without a target are broadcasts. It is forwarded
//!
//! * if it is a broadcast (no target, or target system 0): to every link but the one it came in on;
//! * if it targets system `s`, component 0: to every other link on which system `s` was heard;
//! * if it targets (`s`, `c`): to the other link on which (`s`, `c`) was heard, if any.
//!
//! Frames are forwarded byte for byte (sequence and signature untouched).

use std::collections::HashMap;

use crate::dialect::MavMessage;
use mavlink::Message;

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

    /// The links other than `from` to forward `msg` to, out of `n_links`.
    pub fn forward_to(&self, from: usize, msg: &MavMessage, n_links: usize) -> Vec<usize> {
        let ts = msg.target_system_id().unwrap_or(0);
        let tc = msg.target_component_id().unwrap_or(0);
        if ts == 0 {
            return (0..n_links).filter(|&l| l != from).collect();
        }
        let mut out: Vec<usize> = self
            .seen
            .iter()
            .filter(|(&(s, c), &l)| s == ts && (tc == 0 || c == tc) && l != from)
            .map(|(_, &l)| l)
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// Whether `msg` is addressed to (`sys`, `comp`) (or broadcast).
pub fn is_for(msg: &MavMessage, sys: u8, comp: u8) -> bool {
    let ts = msg.target_system_id().unwrap_or(0);
    let tc = msg.target_component_id().unwrap_or(0);
    (ts == 0 || ts == sys) && (tc == 0 || tc == comp)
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
        assert_eq!(r.forward_to(0, &untargeted, 3), vec![1, 2]);
        assert_eq!(r.forward_to(0, &param_list(0, 0), 3), vec![1, 2]);
        assert_eq!(r.forward_to(0, &param_list(1, 191), 3), vec![2]);
        assert_eq!(r.forward_to(0, &param_list(1, 0), 3), vec![2]);
        // Never back where it came from; nowhere if the target was never heard.
        assert!(r.forward_to(2, &param_list(1, 191), 3).is_empty());
        assert!(r.forward_to(0, &param_list(7, 1), 3).is_empty());
        assert!(is_for(&param_list(1, 0), 1, 1));
        assert!(is_for(&param_list(0, 0), 1, 1));
        assert!(!is_for(&param_list(1, 191), 1, 1));
        assert!(is_for(&untargeted, 1, 1));
    }
}
