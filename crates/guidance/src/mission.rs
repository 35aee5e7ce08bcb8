//! The guidance's own mission (component 191): its items, held by `flowguide-mission`'s
//! mission protocol server, their progress, and how it is reported (MISSION_CURRENT, and
//! MISSION_ITEM_REACHED with a STATUSTEXT per item reached).
//!
//! **Protocol** (mission_type 0): [`flowguide_mission::server`] as the vehicle speaks it, with
//! [`options`]: no home at item 0 (item 0 is the first to fly), MISSION_REQUEST_INT, a request
//! sent again after 1 s (wall) without an item and the upload given up after 8 s of silence
//! (MISSION_ACK OPERATION_CANCELLED), as ArduPilot does. An upload replaces the items only when
//! it is whole; then the progress starts over (not started, at item 0). MISSION_SET_CURRENT moves
//! the current item (answered with MISSION_CURRENT either way).
//!
//! **Items**: checked by [`flowguide_mission::item`] (commands, parameters with NaN where
//! MAVLink gives it a meaning, frames, coordinates: x, y = degrees x 1e7 in global frames,
//! metres x 1e4 north / east in LOCAL_NED; a point outside the flow domain is
//! `INVALID_PARAM5_X` north / south, `INVALID_PARAM6_Y` east / west), then by [`accept`]: only
//! the commands the guidance flies, `NAV_WAYPOINT` (reached within param2 m, 0: the guidance's
//! `waypoint_radius_m`, then param1 s of station-keeping), `NAV_LOITER_TIME` (param1 s of
//! station-keeping from arrival) and `NAV_LOITER_UNLIM` (station-keeping for good), the others
//! `MAV_MISSION_UNSUPPORTED`; a point on land (or in a hole of a gridded current) is
//! `INVALID_PARAM5_X`. Vehicle seconds throughout. After the last item the vehicle keeps station
//! at its point.
//!
//! Every change is persisted ([`StateChange::Mission`], a [`SavedMission`]: the items' wire
//! fields and the progress); a restored mission is checked again ([`MissionState::restore`]).

use flowguide_core::flow::{FlowField, Place, Vec2};
use flowguide_core::frames::ModelFrame;
use flowguide_mavlink::dialect::{
    MavMessage, MavMissionResult, MavSeverity, MissionState as WireMissionState,
    MISSION_CURRENT_DATA, MISSION_ITEM_REACHED_DATA,
};
use flowguide_mavlink::out::statustext;
use flowguide_mission::server::result_name;
use flowguide_mission::{
    Change, Cmd, Ctx, Geo, Home, MissionItem, Options, Request, Server, WireItem,
};

use crate::effect::{Effect, Push, StateChange};
use crate::saved::SavedMission;

/// How the guidance's mission protocol server behaves: ArduPilot's resends, timeout and store,
/// MISSION_REQUEST_INT, and no home at item 0 (the guidance has none to report).
pub fn options() -> Options {
    Options {
        home_at_0: false,
        request: Request::Int,
        ..Options::ardupilot()
    }
}

/// The guidance's own check of an item that passed [`flowguide_mission::item`]'s: a command it
/// flies, at a point on the `flow`'s water.
pub fn accept<F: FlowField>(item: &MissionItem, flow: &F) -> Result<(), MavMissionResult> {
    match item.cmd {
        Cmd::Waypoint { .. } | Cmd::LoiterTime { .. } | Cmd::LoiterUnlim => {}
        _ => return Err(MavMissionResult::MAV_MISSION_UNSUPPORTED),
    }
    match item.target.map(|p| flow.place(p)) {
        Some(Place::Water) => Ok(()),
        // Inside the domain but on land (or in a hole of the grid): x (latitude) refused.
        _ => Err(MavMissionResult::MAV_MISSION_INVALID_PARAM5_X),
    }
}

/// The whole check of an item of the guidance's mission: [`MissionItem::from_wire`], then
/// [`accept`].
pub fn check_item<F: FlowField>(
    wire: WireItem,
    geo: &Geo,
    flow: &F,
) -> Result<MissionItem, MavMissionResult> {
    let item = MissionItem::from_wire(wire, geo)?;
    accept(&item, flow)?;
    Ok(item)
}

/// A persisted item that the check in force refuses.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("mission item {seq} is refused now ({})", result_name(*.code))]
pub struct RefusedItem {
    pub seq: usize,
    pub code: MavMissionResult,
}

/// Where the guidance's mission stands.
#[derive(Debug, Clone)]
pub struct MissionState {
    /// The items and the upload under way.
    server: Server,
    /// Index of the item being flown.
    pub current: usize,
    /// Started (MISSION_START) and not superseded by a reposition.
    pub active: bool,
    /// Vehicle time (s) at which the current item's point was first reached.
    pub arrived_at: Option<f64>,
    /// The current item has been reported reached (loiter items report on arrival).
    pub reported: bool,
    /// The last item is done (reported once).
    pub finished: bool,
}

impl Default for MissionState {
    fn default() -> Self {
        Self::with_items(Vec::new())
    }
}

/// What one progress check found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Progress {
    /// Items reached now (MISSION_ITEM_REACHED to send).
    pub reached: Vec<usize>,
    /// The current item changed.
    pub advanced: bool,
    /// The last item finished (not for LOITER_UNLIM, which never finishes).
    pub completed: bool,
}

impl Progress {
    /// Whether anything changed (the mission is then persisted and MISSION_CURRENT sent).
    pub fn changed(&self) -> bool {
        !self.reached.is_empty() || self.advanced || self.completed
    }

    /// What the ground station is told: MISSION_ITEM_REACHED and a STATUSTEXT per item
    /// reached, and a STATUSTEXT when the mission completes.
    pub fn messages(&self) -> Vec<MavMessage> {
        let mut out = Vec::new();
        for &seq in &self.reached {
            out.push(MavMessage::MISSION_ITEM_REACHED(
                MISSION_ITEM_REACHED_DATA { seq: seq as u16 },
            ));
            out.push(statustext(
                MavSeverity::MAV_SEVERITY_INFO,
                &format!("reached mission item {seq}"),
            ));
        }
        if self.completed {
            out.push(statustext(
                MavSeverity::MAV_SEVERITY_INFO,
                "mission complete: keeping station",
            ));
        }
        out
    }
}

impl MissionState {
    /// A mission of checked `items`, not started.
    pub fn with_items(items: Vec<MissionItem>) -> Self {
        Self {
            server: Server::new(options(), items),
            current: 0,
            active: false,
            arrived_at: None,
            reported: false,
            finished: false,
        }
    }

    /// A persisted mission, its items checked again against `geo` and the `flow`'s water.
    pub fn restore<F: FlowField>(
        saved: SavedMission,
        geo: &Geo,
        flow: &F,
    ) -> Result<Self, RefusedItem> {
        let items = saved
            .items
            .into_iter()
            .enumerate()
            .map(|(seq, w)| check_item(w, geo, flow).map_err(|code| RefusedItem { seq, code }))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            current: saved.current,
            active: saved.active,
            arrived_at: saved.arrived_at,
            reported: saved.reported,
            finished: saved.finished,
            ..Self::with_items(items)
        })
    }

    /// What is persisted.
    pub fn saved(&self) -> SavedMission {
        SavedMission {
            items: self.items().iter().map(|i| i.wire.clone()).collect(),
            current: self.current,
            active: self.active,
            arrived_at: self.arrived_at,
            reported: self.reported,
            finished: self.finished,
        }
    }

    /// The items (item 0 first).
    pub fn items(&self) -> &[MissionItem] {
        self.server.items()
    }

    /// A mission-protocol message from `from` at wall time `now` (any other is ignored); the
    /// items uploaded are checked against `geo` and the `flow`'s water.
    // MISSION_SET_CURRENT is deprecated but still sent by older GCSs.
    #[allow(deprecated)]
    pub fn on_message<F: FlowField>(
        &mut self,
        from: (u8, u8),
        msg: &MavMessage,
        now: f64,
        geo: &Geo,
        flow: &F,
        out: &mut Vec<Effect<F>>,
    ) {
        if let MavMessage::MISSION_SET_CURRENT(s) = msg {
            if (s.seq as usize) < self.items().len() {
                self.set_current(s.seq as usize);
                out.persist(StateChange::Mission(self.saved()));
            }
            out.send(self.current_message());
            return;
        }
        let flies = |item: &MissionItem| accept(item, flow);
        let ctx = Ctx {
            geo: *geo,
            current: self.current as u16,
            home: Home::default(),
            accept: Some(&flies),
        };
        let mut msgs = Vec::new();
        let change = self.server.handle(from, msg, now, &ctx, &mut msgs);
        if let Some(change) = change {
            // New items (or none): the progress starts over; saved before the ACK goes out.
            self.set_current(0);
            self.active = false;
            tracing::info!(items = self.items().len(), ?change, "mission stored");
            out.persist(StateChange::Mission(self.saved()));
        }
        msgs.into_iter().for_each(|m| out.send(m));
        match change {
            Some(Change::Replaced) => out.send(self.current_message()),
            Some(Change::Cleared) => out.send(statustext(
                MavSeverity::MAV_SEVERITY_INFO,
                "mission cleared",
            )),
            None => {}
        }
    }

    /// The upload's resends and timeout at wall time `now`.
    pub fn on_timer(&mut self, now: f64, out: &mut Vec<MavMessage>) {
        if self.server.on_timer(now, out) {
            tracing::warn!("mission upload given up");
        }
    }

    /// Makes item `seq` the current one, not yet reached.
    pub fn set_current(&mut self, seq: usize) {
        self.current = seq;
        self.arrived_at = None;
        self.reported = false;
        self.finished = false;
    }

    /// MISSION_CURRENT: the current item, the count, the mission's state and the plan id.
    pub fn current_message(&self) -> MavMessage {
        let state = if self.items().is_empty() {
            WireMissionState::MISSION_STATE_NO_MISSION
        } else if self.finished {
            WireMissionState::MISSION_STATE_COMPLETE
        } else if self.active {
            WireMissionState::MISSION_STATE_ACTIVE
        } else {
            WireMissionState::MISSION_STATE_NOT_STARTED
        };
        MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
            seq: self.current as u16,
            total: self.items().len() as u16,
            mission_state: state,
            mission_id: self.server.plan_id(),
            ..Default::default()
        })
    }

    /// The point to steer to, if a mission is active.
    pub fn goal(&self) -> Option<Vec2> {
        self.active
            .then(|| self.items().get(self.current).and_then(|i| i.target))
            .flatten()
    }

    /// Advances the mission given the vehicle at `pos` (model) at vehicle time `tau_s`; an item
    /// without a radius of its own is reached within `default_radius_m`.
    pub fn progress(
        &mut self,
        pos: Vec2,
        tau_s: f64,
        frames: &ModelFrame,
        default_radius_m: f64,
    ) -> Progress {
        let mut p = Progress::default();
        if !self.active {
            return p;
        }
        let Some(item) = self.items().get(self.current) else {
            return p;
        };
        let (cmd, target, radius_m) = (item.cmd, item.target, item.radius_m(default_radius_m));
        let reached = match target {
            Some(t) => frames.len_scale_m * (pos[0] - t[0]).hypot(pos[1] - t[1]) <= radius_m,
            None => true,
        };
        if self.arrived_at.is_none() && reached {
            self.arrived_at = Some(tau_s);
        }
        let Some(arrived) = self.arrived_at else {
            return p;
        };
        let done = match cmd {
            Cmd::Waypoint { hold_s, .. } | Cmd::LoiterTime { hold_s } => tau_s - arrived >= hold_s,
            Cmd::LoiterUnlim => false,
            // Not flown (refused at upload): done at once.
            _ => true,
        };
        if !self.reported && (done || cmd == Cmd::LoiterUnlim) {
            p.reached.push(self.current);
            self.reported = true;
        }
        if done {
            if self.current + 1 < self.items().len() {
                self.current += 1;
                self.arrived_at = None;
                self.reported = false;
                p.advanced = true;
            } else if !self.finished {
                self.finished = true;
                p.completed = true;
            }
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flowguide_core::flow::DoubleGyre;
    use flowguide_mavlink::dialect::{MavCmd, MavFrame};

    const RADIUS_M: f64 = 5.0;

    fn wire(cmd: MavCmd, n: i32, e: i32, p1: f32) -> WireItem {
        WireItem {
            command: cmd as u16,
            frame: MavFrame::MAV_FRAME_LOCAL_NED as u8,
            params: [p1, 0.0, 0.0, 0.0],
            x: n,
            y: e,
            z: 0.0,
            autocontinue: 1,
        }
    }

    /// `f` on the default frames and the double gyre's domain and water.
    fn on_gyre<T>(f: impl FnOnce(&Geo, &DoubleGyre) -> T) -> T {
        let frames = ModelFrame::default();
        let flow = DoubleGyre::default();
        let geo = Geo {
            frames: &frames,
            domain: flow.domain(),
        };
        f(&geo, &flow)
    }

    fn check(w: WireItem) -> Result<MissionItem, MavMissionResult> {
        on_gyre(|geo, flow| check_item(w, geo, flow))
    }

    /// A started mission of `items` (command, north, east in metres x 1e4, param1).
    fn started(items: &[(MavCmd, i32, i32, f32)]) -> MissionState {
        let items = items
            .iter()
            .map(|&(c, n, e, p1)| check(wire(c, n, e, p1)).unwrap())
            .collect();
        let mut m = MissionState::with_items(items);
        m.active = true;
        m
    }

    #[test]
    fn only_the_commands_it_flies_on_water() {
        let loiter = wire(MavCmd::MAV_CMD_NAV_LOITER_UNLIM, 500_000, 1_500_000, 0.0);
        assert_eq!(check(loiter).unwrap().target, Some([1.5, 0.5]));
        for cmd in [
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            MavCmd::MAV_CMD_NAV_GUIDED_ENABLE,
            MavCmd::MAV_CMD_NAV_LAND,
        ] {
            assert_eq!(
                check(wire(cmd, 500_000, 500_000, 1.0)),
                Err(MavMissionResult::MAV_MISSION_UNSUPPORTED),
                "{cmd:?}"
            );
        }
    }

    #[test]
    fn waypoint_then_timed_loiter_then_unlimited_and_a_waypoints_hold() {
        let f = ModelFrame::default();
        let mut m = started(&[
            (MavCmd::MAV_CMD_NAV_WAYPOINT, 500_000, 500_000, 0.0),
            (MavCmd::MAV_CMD_NAV_LOITER_TIME, 500_000, 1_000_000, 30.0),
            (MavCmd::MAV_CMD_NAV_LOITER_UNLIM, 500_000, 1_500_000, 0.0),
        ]);
        assert_eq!(m.goal(), Some([0.5, 0.5]));
        assert_eq!(
            m.progress([0.9, 0.9], 0.0, &f, RADIUS_M),
            Progress::default()
        );
        let p = m.progress([0.52, 0.5], 1.0, &f, RADIUS_M); // 2 m away: reached
        assert_eq!((p.reached, p.advanced), (vec![0], true));
        m.progress([1.0, 0.5], 10.0, &f, RADIUS_M); // arrive at the loiter
        assert!(m
            .progress([1.0, 0.5], 39.0, &f, RADIUS_M)
            .reached
            .is_empty());
        let p = m.progress([1.0, 0.5], 40.0, &f, RADIUS_M);
        assert_eq!((p.reached, p.advanced), (vec![1], true));
        let p = m.progress([1.5, 0.5], 50.0, &f, RADIUS_M);
        assert_eq!(
            (p.reached, p.advanced, p.completed),
            (vec![2], false, false)
        );
        assert!(
            m.progress([1.5, 0.5], 60.0, &f, RADIUS_M)
                .reached
                .is_empty(),
            "reported once"
        );
        assert_eq!(m.goal(), Some([1.5, 0.5]));
        // A waypoint holds param1 s from arrival (as the vehicle's and ArduPilot Rover's do).
        let mut m = started(&[
            (MavCmd::MAV_CMD_NAV_WAYPOINT, 500_000, 500_000, 20.0),
            (MavCmd::MAV_CMD_NAV_LOITER_UNLIM, 500_000, 1_500_000, 0.0),
        ]);
        assert!(!m.progress([0.5, 0.5], 5.0, &f, RADIUS_M).changed());
        assert!(!m.progress([0.5, 0.5], 24.0, &f, RADIUS_M).changed());
        let p = m.progress([0.5, 0.5], 25.0, &f, RADIUS_M);
        assert_eq!((p.reached, p.advanced), (vec![0], true));
    }

    #[test]
    fn saved_and_restored_it_is_the_same_and_checked_again() {
        let restore = |s: SavedMission| on_gyre(|geo, flow| MissionState::restore(s, geo, flow));
        let mut yaw = wire(MavCmd::MAV_CMD_NAV_WAYPOINT, 500_000, 500_000, 0.0);
        yaw.params[3] = f32::NAN;
        let mut m = MissionState::with_items(vec![check(yaw).unwrap()]);
        m.active = true;
        m.arrived_at = Some(3.0);
        let text = serde_json::to_string(&m.saved()).unwrap();
        let r = restore(serde_json::from_str(&text).unwrap()).unwrap();
        assert!(r.items()[0].wire.params[3].is_nan());
        assert_eq!(
            (r.current, r.active, r.arrived_at, r.items()[0].target),
            (0, true, Some(3.0), Some([0.5, 0.5]))
        );
        // A point the domain in force does not cover.
        let mut far = m.saved();
        far.items[0].x = 5_000_000;
        assert_eq!(
            restore(far).unwrap_err(),
            RefusedItem {
                seq: 0,
                code: MavMissionResult::MAV_MISSION_INVALID_PARAM5_X
            }
        );
    }
}
