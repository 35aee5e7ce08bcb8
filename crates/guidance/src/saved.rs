//! The guidance's own mission as it is persisted ([`crate::effect::StateChange::Mission`],
//! written by [`crate::store`]): the items' wire fields (MISSION_ITEM_INT's, as
//! `flowguide-mission` holds them: x, y = degrees x 1e7 in global frames, metres x 1e4 in
//! LOCAL_NED) and the progress (vehicle seconds). Its own module so that the effects and the
//! mission both use it without importing each other.

use flowguide_mission::WireItem;
use serde::{Deserialize, Serialize};

/// The mission as persisted: the items' wire fields and the progress.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SavedMission {
    pub items: Vec<WireItem>,
    /// Index of the item being flown.
    pub current: usize,
    /// Started (MISSION_START) and not superseded by a reposition.
    pub active: bool,
    /// Vehicle time (s) at which the current item's point was first reached.
    pub arrived_at: Option<f64>,
    /// The current item has been reported reached.
    pub reported: bool,
    /// The last item is done.
    pub finished: bool,
}
