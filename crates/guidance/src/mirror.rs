//! The vehicle's mission, mirrored: the guidance is a *client* of the autopilot's mission
//! protocol (component 1), downloads the plan the ground station uploaded there, and flies it
//! flow-aware while the vehicle is in GUIDED, keeping the autopilot's current item in step so
//! every ground station shows the progress.
//!
//! **Download** (as MAVProxy's `wp list`): MISSION_REQUEST_LIST -> MISSION_COUNT n (home
//! included; `opaque_id` = the plan id where the autopilot has one) -> MISSION_REQUEST_INT 0 ..
//! n-1 -> MISSION_ITEM_INT, one at a time; whatever is unanswered is asked again every
//! [`RESEND_S`] (wall) until it is answered (an autopilot busy with an upload says DENIED: the
//! guidance asks again). A download whose items do not give the `opaque_id` announced (the plan
//! changed half-way) starts again. No final MISSION_ACK (ArduPilot expects none).
//!
//! **When**: when the vehicle is first heard, after a reboot or a link loss, and whenever the
//! plan the vehicle reports differs from the one mirrored: MISSION_CURRENT.mission_id (and a
//! MISSION_ACK's `opaque_id`) against the mirrored plan id ([`flowguide_mission::plan`]), or,
//! from an autopilot that sends 0 there (ArduPilot's releases), MISSION_CURRENT.total against
//! the number of items mirrored.
//!
//! **Items** (item 0 is home: never a goal, only RTL's point): each is checked as the guidance
//! checks its own ([`flowguide_mission::item`]) and against the flow's land: a point outside
//! the flow domain or on land, or a NAV command it cannot fly, is *refused*: the guidance stops
//! there, idle, and says why ("mission item 3 not flown: INVALID_PARAM5_X"); a DO or CONDITION
//! command it does not know (id >= 112) is passed over.
//!
//! **Flying it in GUIDED** ([`Mirror::progress`]): the item flown is the autopilot's current
//! one (MISSION_CURRENT.seq; 0 means 1). NAV_WAYPOINT: reached within its param2 m (0: the
//! guidance's `waypoint_radius_m`), then param1 s of station-keeping; NAV_LOITER_TIME: param1
//! s of station-keeping from arrival; NAV_LOITER_UNLIM: station-keeping for good;
//! NAV_RETURN_TO_LAUNCH: to home; NAV_GUIDED_ENABLE on: to its point, if it has one; other
//! items are done at once. Vehicle seconds throughout. An item done: MISSION_ITEM_REACHED and
//! MISSION_SET_CURRENT to the next one, sent again every [`RESEND_S`] until MISSION_CURRENT
//! shows it (ArduPilot echoes MISSION_CURRENT at once). A current item the vehicle reports
//! that is neither the one flown nor the one asked for was chosen by someone else (a ground
//! station's `wp set`): the guidance follows it. After the last item it keeps station at the
//! last point ("mission complete").
//!
//! **In AUTO** the autopilot flies, and moves the current item itself; a NAV_GUIDED_ENABLE
//! item (param1 > 0.5) with a point hands the steering to the guidance, which flies to that
//! point until the autopilot finds it within WP_RADIUS and goes on ([`Mirror::handover_goal`]).

// MISSION_SET_CURRENT is deprecated in MAVLink, but ArduPilot answers it and GCSs send it.
#![allow(deprecated)]

use flowguide_core::flow::Vec2;
use flowguide_core::frames::ModelFrame;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::statustext;
use flowguide_mission::plan::plan_id;
use flowguide_mission::server::result_name;
use flowguide_mission::{Cmd, Geo, MissionItem, WireItem};

use crate::ids::VEHICLE_COMP;
use crate::phase::IdleReason;

/// Seconds (wall) before an unanswered request of the download, or an unconfirmed
/// MISSION_SET_CURRENT, is sent again.
pub const RESEND_S: f64 = 1.0;

/// Commands from this id up are DO and CONDITION commands: one the guidance does not know is
/// passed over instead of stopping the mission.
const FIRST_NON_NAV_COMMAND: u16 = 112;

/// What the guidance does with one item of the vehicle's mission.
#[derive(Debug, Clone, PartialEq)]
pub enum Entry {
    /// Flown (or, for an item without a point, done at once).
    Fly(MissionItem),
    /// A DO or CONDITION command the guidance does not act on: passed over.
    Skip,
    /// Not flown: the guidance stops at it, with this code.
    Refused(MavMissionResult),
}

impl Entry {
    /// The entry for `wire`: checked against the domain (`geo`) and the water (`water`).
    pub fn of(wire: WireItem, geo: &Geo, water: &dyn Fn(Vec2) -> bool) -> Self {
        let command = wire.command;
        match MissionItem::from_wire(wire, geo) {
            Ok(item) => match item.target {
                Some(p) if !water(p) => {
                    Entry::Refused(MavMissionResult::MAV_MISSION_INVALID_PARAM5_X)
                }
                _ => Entry::Fly(item),
            },
            Err(MavMissionResult::MAV_MISSION_UNSUPPORTED) if command >= FIRST_NON_NAV_COMMAND => {
                Entry::Skip
            }
            Err(r) => Entry::Refused(r),
        }
    }
}

/// MISSION_CURRENT as the vehicle last sent it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Reported {
    seq: u16,
    total: u16,
    id: u32,
}

#[derive(Debug, Clone)]
struct Download {
    /// MISSION_COUNT's count and opaque id, once heard.
    count: Option<(u16, u32)>,
    /// Items 0 (home) .. received so far.
    wires: Vec<WireItem>,
    asked_s: f64,
}

#[derive(Debug, Clone, Copy)]
struct SetCurrent {
    from: u16,
    to: u16,
    sent_s: f64,
}

/// The mirrored mission and the guidance's progress through it.
#[derive(Debug, Clone, Default)]
pub struct Mirror {
    /// The vehicle's system id.
    sys: u8,
    /// Items 1..=n at index seq - 1.
    entries: Vec<Entry>,
    /// Home (item 0), in the model frame, if inside the domain.
    home: Option<Vec2>,
    /// Id of the plan mirrored; `None` before the first download.
    plan: Option<u32>,
    download: Option<Download>,
    vehicle: Option<Reported>,
    /// The item being flown (1-based).
    flying: u16,
    /// Vehicle time (s) the current item's point was reached.
    arrived_s: Option<f64>,
    /// The last item is done.
    complete: bool,
    pending: Option<SetCurrent>,
    /// Downloads finished.
    pub downloads: u64,
}

fn to_vehicle_list(sys: u8) -> MavMessage {
    MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
        target_system: sys,
        target_component: VEHICLE_COMP,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

fn to_vehicle_request(sys: u8, seq: u16) -> MavMessage {
    MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: sys,
        target_component: VEHICLE_COMP,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

fn to_vehicle_set_current(sys: u8, seq: u16) -> MavMessage {
    MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA {
        seq,
        target_system: sys,
        target_component: VEHICLE_COMP,
    })
}

fn info(text: &str) -> MavMessage {
    statustext(MavSeverity::MAV_SEVERITY_INFO, text)
}

impl Mirror {
    /// A mirror of the mission of vehicle `sys` (nothing known yet).
    pub fn new(sys: u8) -> Self {
        Self {
            sys,
            flying: 1,
            ..Default::default()
        }
    }

    /// The mirrored items (1..=n at index seq - 1).
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// The id of the plan mirrored, once downloaded.
    pub fn plan_id(&self) -> Option<u32> {
        self.plan
    }

    /// The vehicle's current item as last reported (MISSION_CURRENT.seq).
    pub fn vehicle_seq(&self) -> Option<u16> {
        self.vehicle.map(|r| r.seq)
    }

    /// The item flown in GUIDED (1-based), and whether the last one is done.
    pub fn flying(&self) -> (u16, bool) {
        (self.flying, self.complete)
    }

    /// Whether the mirror may be behind the vehicle's plan.
    pub fn stale(&self) -> bool {
        match (self.plan, self.vehicle) {
            (None, _) => true,
            (Some(_), None) => false,
            (Some(p), Some(r)) if r.id != 0 => p != r.id,
            (Some(_), Some(r)) => r.total as usize != self.entries.len(),
        }
    }

    /// Starts a download unless one is under way.
    pub fn refresh(&mut self, now: f64, out: &mut Vec<MavMessage>) {
        if self.download.is_none() {
            self.restart(now, out);
        }
    }

    /// Starts the download again from MISSION_REQUEST_LIST.
    fn restart(&mut self, now: f64, out: &mut Vec<MavMessage>) {
        self.download = Some(Download {
            count: None,
            wires: Vec::new(),
            asked_s: now,
        });
        out.push(to_vehicle_list(self.sys));
    }

    /// Forgets what the vehicle reported (after a reboot or a link loss) and downloads again.
    pub fn resync(&mut self, now: f64, out: &mut Vec<MavMessage>) {
        self.vehicle = None;
        self.pending = None;
        self.restart(now, out);
    }

    /// Resends what is unanswered (call a few times a second with the wall time).
    pub fn on_timer(&mut self, now: f64, out: &mut Vec<MavMessage>) {
        let sys = self.sys;
        if let Some(d) = self
            .download
            .as_mut()
            .filter(|d| now - d.asked_s >= RESEND_S)
        {
            d.asked_s = now;
            out.push(match d.count {
                None => to_vehicle_list(sys),
                Some(_) => to_vehicle_request(sys, d.wires.len() as u16),
            });
        }
        if let Some(p) = self.pending.as_mut().filter(|p| now - p.sent_s >= RESEND_S) {
            p.sent_s = now;
            out.push(to_vehicle_set_current(sys, p.to));
        }
    }

    /// MISSION_COUNT from the vehicle, to this guidance.
    pub fn on_count(&mut self, c: &MISSION_COUNT_DATA, now: f64, out: &mut Vec<MavMessage>) {
        if c.mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
            return;
        }
        let Some(d) = self.download.as_mut() else {
            return;
        };
        d.count = Some((c.count, c.opaque_id));
        d.wires.clear();
        d.asked_s = now;
        out.push(to_vehicle_request(self.sys, 0));
    }

    /// MISSION_ITEM_INT from the vehicle, to this guidance. `geo` and `water` check the points.
    pub fn on_item(
        &mut self,
        it: &MISSION_ITEM_INT_DATA,
        now: f64,
        geo: &Geo,
        water: &dyn Fn(Vec2) -> bool,
        out: &mut Vec<MavMessage>,
    ) {
        let Some(d) = self.download.as_mut() else {
            return;
        };
        let Some((count, opaque)) = d.count else {
            return;
        };
        if it.mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION
            || it.seq as usize != d.wires.len()
        {
            return;
        }
        d.wires.push(WireItem::of_int(it));
        d.asked_s = now;
        if (d.wires.len() as u16) < count {
            out.push(to_vehicle_request(self.sys, d.wires.len() as u16));
            return;
        }
        let d = self.download.take().expect("a download is under way");
        let items = d.wires.get(1..).unwrap_or(&[]);
        let id = plan_id(items);
        if opaque != 0 && opaque != id {
            // The plan changed while it was being read.
            self.restart(now, out);
            return;
        }
        self.commit(&d.wires, id, geo, water, out);
    }

    fn commit(
        &mut self,
        wires: &[WireItem],
        id: u32,
        geo: &Geo,
        water: &dyn Fn(Vec2) -> bool,
        out: &mut Vec<MavMessage>,
    ) {
        self.downloads += 1;
        self.home = wires
            .first()
            .and_then(|h| MissionItem::from_wire(h.clone(), geo).ok())
            .and_then(|h| h.target);
        let entries: Vec<Entry> = wires
            .iter()
            .skip(1)
            .map(|w| Entry::of(w.clone(), geo, water))
            .collect();
        let changed = self.plan != Some(id) || entries != self.entries;
        self.entries = entries;
        self.plan = Some(id);
        if changed {
            self.arrived_s = None;
            self.complete = false;
            self.pending = None;
            self.flying = self.vehicle.map_or(1, |r| r.seq.max(1));
        }
        tracing::info!(
            items = self.entries.len(),
            plan_id = id,
            "vehicle mission mirrored"
        );
        out.push(info(&format!(
            "guidance: vehicle mission read, {} items",
            self.entries.len()
        )));
        for (i, e) in self.entries.iter().enumerate() {
            if let Entry::Refused(r) = e {
                out.push(statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    &format!(
                        "guidance: mission item {} not flown: {}",
                        i + 1,
                        result_name(*r)
                    ),
                ));
            }
        }
    }

    /// MISSION_ACK from the vehicle, to this guidance: a refusal of the download (an upload
    /// is under way) is asked again on the timer; a different plan id announced starts over.
    pub fn on_ack(&mut self, a: &MISSION_ACK_DATA, now: f64, out: &mut Vec<MavMessage>) {
        if a.mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
            return;
        }
        if a.mavtype == MavMissionResult::MAV_MISSION_INVALID_SEQUENCE && self.download.is_some() {
            // The plan shrank under the download.
            self.restart(now, out);
        } else if a.opaque_id != 0 && Some(a.opaque_id) != self.plan {
            self.refresh(now, out);
        }
    }

    /// MISSION_CURRENT from the vehicle: a stale mirror is downloaded again; the current item
    /// is followed (see the module doc).
    pub fn on_current(&mut self, c: &MISSION_CURRENT_DATA, now: f64, out: &mut Vec<MavMessage>) {
        self.vehicle = Some(Reported {
            seq: c.seq,
            total: c.total,
            id: c.mission_id,
        });
        if self.stale() {
            self.refresh(now, out);
            return;
        }
        let seq = c.seq.max(1);
        match self.pending {
            Some(p) if seq == p.to => self.pending = None,
            Some(p) if seq == p.from => {}
            _ if seq == self.flying => {}
            _ => {
                // Someone else chose the current item.
                self.pending = None;
                self.flying = seq;
                self.arrived_s = None;
                self.complete = false;
            }
        }
    }

    fn entry(&self, seq: u16) -> Option<&Entry> {
        (seq as usize)
            .checked_sub(1)
            .and_then(|i| self.entries.get(i))
    }

    /// Where item `item` takes the vehicle, if anywhere.
    fn point(&self, item: &MissionItem) -> Option<Vec2> {
        match item.cmd {
            Cmd::ReturnToLaunch => self.home,
            Cmd::Waypoint { .. }
            | Cmd::LoiterTime { .. }
            | Cmd::LoiterUnlim
            | Cmd::GuidedEnable { on: true } => item.target,
            _ => None,
        }
    }

    /// The point to fly to in GUIDED, or why there is none.
    pub fn guided_goal(&self) -> Result<Vec2, IdleReason> {
        let seq = self.flying;
        if self.stale() {
            return Err(IdleReason::ReadingMission);
        }
        if self.entries.is_empty() {
            return Err(IdleReason::NoGoal);
        }
        if self.complete {
            // After the last item: keep station at the last point flown to.
            return self
                .entries
                .iter()
                .rev()
                .find_map(|e| match e {
                    Entry::Fly(i) => self.point(i),
                    _ => None,
                })
                .ok_or(IdleReason::NoGoal);
        }
        match self.entry(seq) {
            Some(Entry::Fly(item)) => self.point(item).ok_or(IdleReason::ItemWithoutPoint { seq }),
            Some(&Entry::Refused(code)) => Err(IdleReason::ItemNotFlown { seq, code }),
            Some(Entry::Skip) | None => Err(IdleReason::ItemWithoutPoint { seq }),
        }
    }

    /// In AUTO: the point of the NAV_GUIDED_ENABLE item the vehicle is at, if it is one.
    pub fn handover_goal(&self) -> Option<Vec2> {
        if self.stale() {
            return None;
        }
        let seq = self.vehicle?.seq;
        match self.entry(seq)? {
            Entry::Fly(item) if item.cmd == (Cmd::GuidedEnable { on: true }) => item.target,
            _ => None,
        }
    }

    /// Flying in GUIDED: the vehicle at `pos` (model) at vehicle time `tau_s`, wall time `now`.
    /// Items done are reported (MISSION_ITEM_REACHED) and the next one is made current.
    pub fn progress(
        &mut self,
        pos: Vec2,
        tau_s: f64,
        now: f64,
        frames: &ModelFrame,
        default_radius_m: f64,
        out: &mut Vec<MavMessage>,
    ) {
        if self.stale() || self.complete {
            return;
        }
        // Each pass finishes an item or returns.
        for _ in 0..=self.entries.len() {
            let seq = self.flying;
            let hold_s = match self.entry(seq).cloned() {
                None | Some(Entry::Refused(_)) => return,
                Some(Entry::Skip) => Some(0.0),
                Some(Entry::Fly(item)) => match self.point(&item) {
                    None => Some(0.0),
                    Some(p) => {
                        let d = frames.len_scale_m * (pos[0] - p[0]).hypot(pos[1] - p[1]);
                        if self.arrived_s.is_none() && d <= item.radius_m(default_radius_m) {
                            self.arrived_s = Some(tau_s);
                            if seq as usize != self.entries.len()
                                || !matches!(item.cmd, Cmd::LoiterUnlim)
                            {
                                out.push(info(&format!("guidance: reached mission item {seq}")));
                            }
                        }
                        let Some(at) = self.arrived_s else {
                            return;
                        };
                        match item.cmd {
                            Cmd::Waypoint { hold_s, .. } | Cmd::LoiterTime { hold_s } => {
                                (tau_s - at >= hold_s).then_some(hold_s)
                            }
                            Cmd::LoiterUnlim => None,
                            _ => Some(0.0),
                        }
                    }
                },
            };
            if hold_s.is_none() {
                return;
            }
            out.push(MavMessage::MISSION_ITEM_REACHED(
                MISSION_ITEM_REACHED_DATA { seq },
            ));
            self.arrived_s = None;
            if (seq as usize) < self.entries.len() {
                self.flying = seq + 1;
                self.pending = Some(SetCurrent {
                    from: seq,
                    to: seq + 1,
                    sent_s: now,
                });
                out.push(to_vehicle_set_current(self.sys, seq + 1));
            } else {
                self.complete = true;
                out.push(info("guidance: mission complete, keeping station"));
                return;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flowguide_core::flow::{DoubleGyre, FlowField};
    use flowguide_mission::{Options, Server};

    fn wire(cmd: MavCmd, n_m: f64, e_m: f64, p1: f32) -> WireItem {
        WireItem {
            command: cmd as u16,
            frame: MavFrame::MAV_FRAME_LOCAL_NED as u8,
            params: [p1, 0.0, 0.0, 0.0],
            x: (n_m * 1e4) as i32,
            y: (e_m * 1e4) as i32,
            z: 0.0,
            autocontinue: 1,
        }
    }

    /// The vehicle's mission server and a mirror talking until neither has more to say.
    fn exchange(
        server: &mut Server,
        m: &mut Mirror,
        mut to_vehicle: Vec<MavMessage>,
        geo: &Geo,
        water: &dyn Fn(Vec2) -> bool,
    ) -> Vec<MavMessage> {
        let home = flowguide_mission::Home {
            lat_e7: 0,
            lon_e7: 0,
            alt_m: 1.0,
        };
        let ctx = flowguide_mission::Ctx {
            geo: *geo,
            current: 1,
            home,
            accept: None,
        };
        let mut texts = Vec::new();
        while !to_vehicle.is_empty() {
            let mut replies = Vec::new();
            for msg in to_vehicle.drain(..) {
                server.handle((1, 191), &msg, 0.0, &ctx, &mut replies);
            }
            for r in replies {
                match &r {
                    MavMessage::MISSION_COUNT(c) => m.on_count(c, 0.0, &mut to_vehicle),
                    MavMessage::MISSION_ITEM_INT(i) => {
                        m.on_item(i, 0.0, geo, water, &mut to_vehicle)
                    }
                    MavMessage::MISSION_ACK(a) => m.on_ack(a, 0.0, &mut to_vehicle),
                    _ => {}
                }
            }
            texts.extend(
                to_vehicle
                    .iter()
                    .filter(|x| matches!(x, MavMessage::STATUSTEXT(_)))
                    .cloned(),
            );
            to_vehicle.retain(|x| !matches!(x, MavMessage::STATUSTEXT(_)));
        }
        texts
    }

    #[test]
    fn downloads_checks_refuses_land_and_skips_unknown_do_commands() {
        let frames = ModelFrame::default();
        let geo = Geo {
            frames: &frames,
            domain: DoubleGyre::default().domain(),
        };
        // "Land" east of x = 1.5 for this test.
        let water = |p: Vec2| p[0] < 1.5;
        let check = |w: WireItem| MissionItem::from_wire(w, &geo).unwrap();
        let items = vec![
            check(wire(MavCmd::MAV_CMD_NAV_WAYPOINT, 50.0, 50.0, 0.0)),
            check(wire(MavCmd::MAV_CMD_DO_CHANGE_SPEED, 0.0, 0.0, 0.0)),
            check(wire(MavCmd::MAV_CMD_NAV_LOITER_UNLIM, 50.0, 180.0, 0.0)),
        ];
        let mut server = Server::new(Options::ardupilot(), items);
        let mut m = Mirror::new(1);
        assert!(m.stale());
        let mut out = Vec::new();
        m.refresh(0.0, &mut out);
        exchange(&mut server, &mut m, out, &geo, &water);
        assert_eq!(m.plan_id(), Some(server.plan_id()));
        assert_eq!(m.entries().len(), 3);
        assert!(matches!(m.entries()[1], Entry::Fly(_)));
        assert_eq!(
            m.entries()[2],
            Entry::Refused(MavMissionResult::MAV_MISSION_INVALID_PARAM5_X)
        );
        assert_eq!(
            Entry::of(
                wire(MavCmd::MAV_CMD_DO_SET_SERVO, 0.0, 0.0, 0.0),
                &geo,
                &water
            ),
            Entry::Skip
        );
        assert_eq!(
            Entry::of(wire(MavCmd::MAV_CMD_NAV_LAND, 0.0, 0.0, 0.0), &geo, &water),
            Entry::Refused(MavMissionResult::MAV_MISSION_UNSUPPORTED)
        );
        // The vehicle reports another plan id: the mirror is stale and reads it again.
        let mut out = Vec::new();
        m.on_current(
            &MISSION_CURRENT_DATA {
                seq: 1,
                total: 3,
                mission_id: server.plan_id() ^ 1,
                ..Default::default()
            },
            5.0,
            &mut out,
        );
        assert!(matches!(out[..], [MavMessage::MISSION_REQUEST_LIST(_)]));
        // Unanswered, it is asked again a second later, not before.
        let mut again = Vec::new();
        m.on_timer(5.5, &mut again);
        assert!(again.is_empty());
        m.on_timer(6.0, &mut again);
        assert!(matches!(again[..], [MavMessage::MISSION_REQUEST_LIST(_)]));
    }

    #[test]
    fn guided_progress_sets_the_next_item_current_until_the_vehicle_shows_it() {
        let frames = ModelFrame::default();
        let geo = Geo {
            frames: &frames,
            domain: DoubleGyre::default().domain(),
        };
        let water = |_: Vec2| true;
        let check = |w: WireItem| MissionItem::from_wire(w, &geo).unwrap();
        let items = vec![
            check(wire(MavCmd::MAV_CMD_NAV_WAYPOINT, 50.0, 50.0, 0.0)),
            check(wire(MavCmd::MAV_CMD_NAV_LOITER_TIME, 50.0, 100.0, 30.0)),
        ];
        let mut server = Server::new(Options::ardupilot(), items);
        let mut m = Mirror::new(1);
        let mut out = Vec::new();
        m.refresh(0.0, &mut out);
        exchange(&mut server, &mut m, out, &geo, &water);
        let current = |seq| MISSION_CURRENT_DATA {
            seq,
            total: 2,
            mission_id: server.plan_id(),
            ..Default::default()
        };
        let mut out = Vec::new();
        m.on_current(&current(0), 0.0, &mut out);
        assert_eq!(m.guided_goal(), Ok([0.5, 0.5]));
        m.progress([0.9, 0.9], 1.0, 0.0, &frames, 5.0, &mut out);
        assert!(out.is_empty());
        m.progress([0.52, 0.5], 2.0, 0.0, &frames, 5.0, &mut out);
        assert!(out
            .iter()
            .any(|x| matches!(x, MavMessage::MISSION_ITEM_REACHED(r) if r.seq == 1)));
        assert!(out
            .iter()
            .any(|x| matches!(x, MavMessage::MISSION_SET_CURRENT(s) if s.seq == 2)));
        assert_eq!(m.guided_goal(), Ok([1.0, 0.5]));
        // The stream still shows the old item: the request is repeated, the goal kept.
        let mut out = Vec::new();
        m.on_current(&current(1), 0.5, &mut out);
        m.on_timer(1.0, &mut out);
        assert!(matches!(
            out[..],
            [MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA {
                seq: 2,
                ..
            })]
        ));
        assert_eq!(m.flying(), (2, false));
        m.on_current(&current(2), 1.2, &mut out);
        let mut out = Vec::new();
        m.on_timer(5.0, &mut out);
        assert!(out.is_empty(), "confirmed: no more requests");
        // 30 s of station-keeping from arrival, then the mission is complete.
        m.progress([1.0, 0.5], 10.0, 5.0, &frames, 5.0, &mut out);
        m.progress([1.0, 0.5], 39.0, 5.0, &frames, 5.0, &mut out);
        assert_eq!(m.flying(), (2, false));
        m.progress([1.0, 0.5], 40.0, 5.0, &frames, 5.0, &mut out);
        assert_eq!(m.flying(), (2, true));
        assert_eq!(m.guided_goal(), Ok([1.0, 0.5]));
        // A ground station sets item 1: the guidance follows.
        m.on_current(&current(1), 6.0, &mut out);
        assert_eq!(m.flying(), (1, false));
    }
}
