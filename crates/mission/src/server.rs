//! The mission protocol's server side (mission_type 0), sans-I/O: requests in, replies out,
//! the stored items changed only by a whole, valid transfer. Times are the caller's clock in
//! seconds (the clients' clock: wall time).
//!
//! | message in | answer |
//! |---|---|
//! | MISSION_COUNT n | uploads: MISSION_REQUEST (or _INT) 0 .. n-1, then MISSION_ACK ACCEPTED |
//! | MISSION_WRITE_PARTIAL_LIST a..b | the same for items a..b (replaced, or appended at the end) |
//! | MISSION_ITEM(_INT) | the next request, or the final ACK; errors: see below |
//! | MISSION_REQUEST_LIST | MISSION_COUNT (`opaque_id` = the plan id) |
//! | MISSION_REQUEST_INT / MISSION_REQUEST | MISSION_ITEM_INT / MISSION_ITEM |
//! | MISSION_CLEAR_ALL | MISSION_ACK ACCEPTED, the plan emptied |
//!
//! As ArduPilot (`MissionItemProtocol.cpp`): an upload already under way from another sender is
//! `DENIED`, from the same sender it restarts; a count beyond [`Options::max_items`] is
//! `NO_SPACE`; an item out of turn is `INVALID_SEQUENCE` and one from another sender `DENIED`,
//! neither ending the upload; an item that fails its check ([`crate::item`]) is answered with
//! its code and ends the upload (so does one the server's own check, [`Ctx::accept`], refuses);
//! an item when no upload is under way is `ERROR`; while an
//! upload is under way downloads are `DENIED`; the request is sent again after
//! [`Options::resend_s`] without an item, and the upload is given up after
//! [`Options::abandon_s`] of silence (MISSION_ACK `OPERATION_CANCELLED`, STATUSTEXT "Mission
//! upload timeout"); a request beyond the end is answered with MISSION_COUNT and
//! `INVALID_SEQUENCE`. Other mission types: uploads `UNSUPPORTED`, downloads an empty count.
//!
//! Unlike ArduPilot, which cuts the stored mission to the new count when MISSION_COUNT
//! arrives and writes each item as it comes, the items are staged and replace the stored ones
//! only when the last one is accepted: a refused, cancelled or abandoned upload leaves the
//! stored plan as it was. Two kindnesses to lossy links: an item repeated right after it was
//! accepted (the client did not hear our request) is answered with the request again, not
//! `INVALID_SEQUENCE`; and the last item of a finished upload sent again by its uploader (it
//! did not hear the ACK) is acknowledged again.
//!
//! With [`Options::home_at_0`] (ArduPilot), item 0 is home: it is counted, an uploaded item 0 is
//! checked ([`WireItem::check_coordinates`]) but not stored, and a download of item 0 returns
//! [`Ctx::home`] (NAV_WAYPOINT, frame GLOBAL, z = home altitude above mean sea level).

// MISSION_ITEM and MISSION_REQUEST are deprecated in MAVLink, but ArduPilot speaks them and
// DroneKit knows nothing else.
#![allow(deprecated)]

use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::statustext;

use crate::item::{Geo, MissionItem, WireItem};
use crate::plan::plan_id;

/// Which message asks for the next item of an upload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Request {
    /// MISSION_REQUEST (40), as ArduPilot sends: every client answers it, DroneKit only it.
    Legacy,
    /// MISSION_REQUEST_INT (51).
    Int,
}

/// How a server behaves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Item 0 is home (see the module doc).
    pub home_at_0: bool,
    pub request: Request,
    /// Seconds without an item before the request is sent again.
    pub resend_s: f64,
    /// Seconds without an item before the upload is given up.
    pub abandon_s: f64,
    /// Largest MISSION_COUNT accepted (home included).
    pub max_items: u16,
}

impl Options {
    /// ArduPilot's: home at 0, MISSION_REQUEST, 1 s, 8 s, and a store of 700 items.
    pub fn ardupilot() -> Self {
        Self {
            home_at_0: true,
            request: Request::Legacy,
            resend_s: 1.0,
            abandon_s: 8.0,
            max_items: 700,
        }
    }
}

/// Home, as item 0 reports it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Home {
    pub lat_e7: i32,
    pub lon_e7: i32,
    /// Metres above mean sea level.
    pub alt_m: f32,
}

/// A server's own check of an uploaded item, after the item's ([`MissionItem::from_wire`]):
/// the guidance refuses the commands it does not fly and points on land. The error is the
/// MISSION_ACK result.
pub type Accept<'a> = &'a dyn Fn(&MissionItem) -> Result<(), MavMissionResult>;

/// What a request is answered from besides the stored items.
#[derive(Clone, Copy)]
pub struct Ctx<'a> {
    /// Where uploaded points are checked.
    pub geo: Geo<'a>,
    /// The item reported `current = 1` on download.
    pub current: u16,
    /// Item 0 on download, with [`Options::home_at_0`] (unused without).
    pub home: Home,
    /// A further check of each uploaded item (none: the item's own checks alone).
    pub accept: Option<Accept<'a>>,
}

/// A change of the stored items.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Change {
    /// A whole upload (or a partial one) replaced them.
    Replaced,
    /// MISSION_CLEAR_ALL or a count of zero emptied them.
    Cleared,
}

#[derive(Debug, Clone)]
struct Upload {
    from: (u8, u8),
    next: u16,
    last: u16,
    staged: Vec<MissionItem>,
    /// The item accepted last, to recognise it sent again.
    prev: Option<WireItem>,
    rx_s: f64,
    req_s: f64,
}

/// The server: the stored items and the upload under way.
#[derive(Debug, Clone)]
pub struct Server {
    opts: Options,
    items: Vec<MissionItem>,
    id: u32,
    upload: Option<Upload>,
    /// (uploader, seq, item) of the last item of the last finished upload.
    finished: Option<((u8, u8), u16, WireItem)>,
}

fn ack(to: (u8, u8), result: MavMissionResult, opaque_id: u32) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: to.0,
        target_component: to.1,
        mavtype: result,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id,
    })
}

fn count_msg(to: (u8, u8), count: u16, mission_type: MavMissionType, id: u32) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count,
        target_system: to.0,
        target_component: to.1,
        mission_type,
        opaque_id: id,
    })
}

fn is_mission(t: MavMissionType) -> bool {
    t == MavMissionType::MAV_MISSION_TYPE_MISSION
}

impl Server {
    /// A server holding `items` (home excluded when [`Options::home_at_0`]).
    pub fn new(opts: Options, items: Vec<MissionItem>) -> Self {
        let id = plan_id(items.iter().map(|i| &i.wire));
        Self {
            opts,
            items,
            id,
            upload: None,
            finished: None,
        }
    }

    /// The stored items (home excluded).
    pub fn items(&self) -> &[MissionItem] {
        &self.items
    }

    /// The stored item numbered `seq` on the wire.
    pub fn item(&self, seq: u16) -> Option<&MissionItem> {
        let i = (seq as usize).checked_sub(self.offset() as usize)?;
        self.items.get(i)
    }

    fn offset(&self) -> u16 {
        self.opts.home_at_0 as u16
    }

    /// Items as MISSION_COUNT counts them (home included).
    pub fn count(&self) -> u16 {
        self.items.len() as u16 + self.offset()
    }

    /// The plan id ([`crate::plan`]).
    pub fn plan_id(&self) -> u32 {
        self.id
    }

    /// The uploader, while an upload is under way.
    pub fn uploader(&self) -> Option<(u8, u8)> {
        self.upload.as_ref().map(|u| u.from)
    }

    fn request(&self, to: (u8, u8), seq: u16) -> MavMessage {
        let mission_type = MavMissionType::MAV_MISSION_TYPE_MISSION;
        match self.opts.request {
            Request::Legacy => MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
                seq,
                target_system: to.0,
                target_component: to.1,
                mission_type,
            }),
            Request::Int => MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq,
                target_system: to.0,
                target_component: to.1,
                mission_type,
            }),
        }
    }

    fn commit(&mut self, items: Vec<MissionItem>) {
        self.items = items;
        self.id = plan_id(self.items.iter().map(|i| &i.wire));
    }

    /// Handles one mission-protocol message from `from` at time `now_s`; replies go to `out`.
    /// MISSION_ITEM(_INT) with `current` 2 or 3 (guided goto, altitude change) are not part of
    /// the protocol and are left alone.
    pub fn handle(
        &mut self,
        from: (u8, u8),
        msg: &MavMessage,
        now_s: f64,
        ctx: &Ctx,
        out: &mut Vec<MavMessage>,
    ) -> Option<Change> {
        use MavMissionResult::*;
        match msg {
            MavMessage::MISSION_COUNT(c) => {
                if !is_mission(c.mission_type) {
                    out.push(ack(from, MAV_MISSION_UNSUPPORTED, 0));
                    return None;
                }
                self.start(from, c.count, None, now_s, out)
            }
            MavMessage::MISSION_WRITE_PARTIAL_LIST(p) => {
                if !is_mission(p.mission_type) {
                    out.push(ack(from, MAV_MISSION_UNSUPPORTED, 0));
                    return None;
                }
                let count = self.count() as i32;
                let (a, b) = (p.start_index as i32, p.end_index as i32);
                if a < 0 || a > count || b > count || b < a {
                    out.push(statustext(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "Flight plan update rejected",
                    ));
                    out.push(ack(from, MAV_MISSION_ERROR, 0));
                    return None;
                }
                self.start(from, b as u16 + 1, Some(a as u16), now_s, out)
            }
            MavMessage::MISSION_ITEM_INT(it) if it.current < 2 => {
                if !is_mission(it.mission_type) {
                    out.push(ack(from, MAV_MISSION_UNSUPPORTED, 0));
                    return None;
                }
                self.item_in(from, it.seq, Ok(WireItem::of_int(it)), now_s, ctx, out)
            }
            MavMessage::MISSION_ITEM(it) if it.current < 2 => {
                if !is_mission(it.mission_type) {
                    out.push(ack(from, MAV_MISSION_UNSUPPORTED, 0));
                    return None;
                }
                self.item_in(from, it.seq, WireItem::of_float(it), now_s, ctx, out)
            }
            MavMessage::MISSION_REQUEST_LIST(r) => {
                if self.upload.is_some() {
                    out.push(ack(from, MAV_MISSION_DENIED, 0));
                } else if is_mission(r.mission_type) {
                    out.push(count_msg(from, self.count(), r.mission_type, self.id));
                } else {
                    out.push(count_msg(from, 0, r.mission_type, 0));
                }
                None
            }
            MavMessage::MISSION_REQUEST_INT(r) if is_mission(r.mission_type) => {
                self.item_out(from, r.seq, true, ctx, out);
                None
            }
            MavMessage::MISSION_REQUEST(r) if is_mission(r.mission_type) => {
                self.item_out(from, r.seq, false, ctx, out);
                None
            }
            MavMessage::MISSION_CLEAR_ALL(c) => {
                if !is_mission(c.mission_type) {
                    out.push(ack(from, MAV_MISSION_UNSUPPORTED, 0));
                    return None;
                }
                if self.upload.as_ref().is_some_and(|u| u.from != from) {
                    out.push(ack(from, MAV_MISSION_DENIED, 0));
                    return None;
                }
                // The uploader may cancel its own upload this way.
                self.upload = None;
                self.commit(Vec::new());
                out.push(ack(from, MAV_MISSION_ACCEPTED, 0));
                Some(Change::Cleared)
            }
            _ => None,
        }
    }

    /// Starts an upload of items `first.unwrap_or(0) .. end` (a partial one if `first` is
    /// given).
    fn start(
        &mut self,
        from: (u8, u8),
        end: u16,
        first: Option<u16>,
        now_s: f64,
        out: &mut Vec<MavMessage>,
    ) -> Option<Change> {
        use MavMissionResult::*;
        if self.upload.as_ref().is_some_and(|u| u.from != from) {
            out.push(ack(from, MAV_MISSION_DENIED, 0));
            return None;
        }
        self.upload = None;
        // A new upload: the last one's final item no longer stands for a finished upload.
        self.finished = None;
        if end > self.opts.max_items {
            out.push(ack(from, MAV_MISSION_NO_SPACE, 0));
            out.push(statustext(
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("Only {} items are supported", self.opts.max_items),
            ));
            return None;
        }
        let next = first.unwrap_or(0);
        if end == 0 {
            self.commit(Vec::new());
            out.push(ack(from, MAV_MISSION_ACCEPTED, 0));
            return Some(Change::Cleared);
        }
        let staged = if first.is_some() {
            self.items.clone()
        } else {
            Vec::with_capacity(end as usize)
        };
        self.upload = Some(Upload {
            from,
            next,
            last: end - 1,
            staged,
            prev: None,
            rx_s: now_s,
            req_s: now_s,
        });
        out.push(self.request(from, next));
        None
    }

    fn item_in(
        &mut self,
        from: (u8, u8),
        seq: u16,
        wire: Result<WireItem, MavMissionResult>,
        now_s: f64,
        ctx: &Ctx,
        out: &mut Vec<MavMessage>,
    ) -> Option<Change> {
        use MavMissionResult::*;
        let offset = self.offset();
        let Some(up) = self.upload.as_mut() else {
            let again = matches!((&self.finished, &wire),
                (Some((f, s, w)), Ok(x)) if *f == from && *s == seq && w == x);
            let result = if again {
                MAV_MISSION_ACCEPTED
            } else {
                MAV_MISSION_ERROR
            };
            out.push(ack(from, result, if again { self.id } else { 0 }));
            return None;
        };
        if from != up.from {
            out.push(ack(from, MAV_MISSION_DENIED, 0));
            return None;
        }
        if seq != up.next {
            let repeated = seq + 1 == up.next && wire.as_ref().ok() == up.prev.as_ref();
            if repeated {
                up.rx_s = now_s;
                up.req_s = now_s;
                let next = up.next;
                out.push(self.request(from, next));
            } else {
                out.push(ack(from, MAV_MISSION_INVALID_SEQUENCE, 0));
            }
            return None;
        }
        let checked = wire.and_then(|w| {
            if seq < offset {
                w.check_coordinates().map(|()| (w, None))
            } else {
                MissionItem::from_wire(w.clone(), &ctx.geo)
                    .and_then(|i| ctx.accept.map_or(Ok(()), |accept| accept(&i)).map(|()| i))
                    .map(|i| (w, Some(i)))
            }
        });
        let (w, item) = match checked {
            Ok(x) => x,
            Err(result) => {
                self.upload = None;
                out.push(ack(from, result, 0));
                out.push(statustext(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    &format!("Mission item {seq} refused: {}", result_name(result)),
                ));
                return None;
            }
        };
        if let Some(item) = item {
            let i = (seq - offset) as usize;
            if i < up.staged.len() {
                up.staged[i] = item;
            } else if i == up.staged.len() {
                up.staged.push(item);
            } else {
                self.upload = None;
                out.push(ack(from, MAV_MISSION_ERROR, 0));
                return None;
            }
        }
        up.prev = Some(w.clone());
        up.rx_s = now_s;
        up.req_s = now_s;
        up.next += 1;
        if up.next <= up.last {
            let next = up.next;
            out.push(self.request(from, next));
            return None;
        }
        let up = self.upload.take().expect("an upload is under way");
        self.commit(up.staged);
        self.finished = Some((from, seq, w));
        out.push(statustext(
            MavSeverity::MAV_SEVERITY_INFO,
            "Flight plan received",
        ));
        out.push(ack(from, MAV_MISSION_ACCEPTED, self.id));
        Some(Change::Replaced)
    }

    fn item_out(&self, to: (u8, u8), seq: u16, int: bool, ctx: &Ctx, out: &mut Vec<MavMessage>) {
        if self.upload.is_some() {
            out.push(ack(to, MavMissionResult::MAV_MISSION_DENIED, 0));
            return;
        }
        let home = self.opts.home_at_0 && seq == 0;
        let wire = if home {
            WireItem {
                command: MavCmd::MAV_CMD_NAV_WAYPOINT as u16,
                frame: MavFrame::MAV_FRAME_GLOBAL as u8,
                params: [0.0; 4],
                x: ctx.home.lat_e7,
                y: ctx.home.lon_e7,
                z: ctx.home.alt_m,
                autocontinue: 1,
            }
        } else if let Some(item) = self.item(seq) {
            item.wire.clone()
        } else {
            let mt = MavMissionType::MAV_MISSION_TYPE_MISSION;
            out.push(count_msg(to, self.count(), mt, self.id));
            out.push(ack(to, MavMissionResult::MAV_MISSION_INVALID_SEQUENCE, 0));
            return;
        };
        let current = seq == ctx.current;
        out.push(if int {
            MavMessage::MISSION_ITEM_INT(wire.to_int(seq, current, to))
        } else {
            MavMessage::MISSION_ITEM(wire.to_float(seq, current, to))
        });
    }

    /// Resends and gives up on time (call a few times a second); messages for the uploader go
    /// to `out`. Returns whether the upload was given up now.
    pub fn on_timer(&mut self, now_s: f64, out: &mut Vec<MavMessage>) -> bool {
        let Some(up) = self.upload.as_mut() else {
            return false;
        };
        if now_s - up.rx_s > self.opts.abandon_s {
            let from = up.from;
            self.upload = None;
            out.push(statustext(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Mission upload timeout",
            ));
            out.push(ack(
                from,
                MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
                0,
            ));
            return true;
        }
        if now_s - up.req_s > self.opts.resend_s {
            up.req_s = now_s;
            let (from, next) = (up.from, up.next);
            out.push(self.request(from, next));
        }
        false
    }
}

/// The MAV_MISSION_RESULT name without its prefix ("INVALID_PARAM5_X").
pub fn result_name(r: MavMissionResult) -> String {
    let s = format!("{r:?}");
    s.strip_prefix("MAV_MISSION_").unwrap_or(&s).to_string()
}
