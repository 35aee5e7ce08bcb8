//! The vehicle's autopilot and the guidance in one loop, without sockets or a clock: the
//! bench's link 1 is the companion link, everything the autopilot sends there goes to the
//! guidance at once and everything the guidance sends for the autopilot comes back at once;
//! link 0 is the ground station's. Deterministic: vehicle time by physics steps, wall time
//! following it at the speedup, every solve run inline.

use std::collections::VecDeque;

use flowguide_config::Config;
use flowguide_core::flow::Flow;
use flowguide_core::mpc::NoClock;
use flowguide_guidance::{Guidance, Inline};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::route::is_for;
use flowguide_mavlink::MavMessage;
use flowguide_sitl::mission_run::gcs::{mission_count, Command};
use flowguide_vehicle::outbox::Out;

use super::bench::{frame, Bench, GCS};

/// The guidance's identity.
pub const COMPANION: (u8, u8) = (1, 191);

enum Hop {
    ToGuidance(MavMessage),
    ToVehicle(MavMessage),
}

/// A vehicle and its guidance.
pub struct Duo {
    pub b: Bench,
    pub g: Inline<Flow>,
    /// Everything the ground station's link got.
    pub gcs_heard: Vec<MavMessage>,
    /// What the guidance said (STATUSTEXT).
    pub guidance_texts: Vec<String>,
}

impl Duo {
    /// A vehicle booted as `cfg` says and a guidance with no state directory; the guidance's
    /// first heartbeat has reached the vehicle.
    pub fn new(cfg: Config) -> Self {
        let flow = cfg.flow.model().expect("a core model").clone();
        let g = Inline::new(Guidance::new(flow, &cfg.guidance_config()), None, NoClock);
        let mut d = Self {
            b: Bench::new(cfg),
            g,
            gcs_heard: Vec::new(),
            guidance_texts: Vec::new(),
        };
        let hb = d.g.heartbeat();
        d.flow(vec![Hop::ToVehicle(hb)]);
        d
    }

    fn flow(&mut self, hops: Vec<Hop>) {
        let mut q: VecDeque<Hop> = hops.into();
        while let Some(h) = q.pop_front() {
            match h {
                Hop::ToGuidance(m) => {
                    let wall = self.b.wall_s;
                    let out = self.g.on_frame(&frame((1, 1), m), wall);
                    q.extend(out.into_iter().map(Hop::ToVehicle));
                }
                Hop::ToVehicle(m) => {
                    if let MavMessage::STATUSTEXT(s) = &m {
                        self.guidance_texts
                            .push(flowguide_mavlink::out::text_of(&s.text[..]));
                    }
                    if is_for(&m, 1, 1) {
                        let outs = self.b.send_from(1, COMPANION, m);
                        q.extend(self.route(outs));
                    }
                }
            }
        }
    }

    /// The autopilot's output: link 0's kept, link 1's for the guidance.
    fn route(&mut self, outs: Vec<Out>) -> Vec<Hop> {
        let mut hops = Vec::new();
        for o in outs {
            if o.dest.includes(0) {
                self.gcs_heard.push(o.msg.clone());
            }
            if o.dest.includes(1) {
                hops.push(Hop::ToGuidance(o.msg));
            }
        }
        hops
    }

    /// `msg` from the ground station on link 0: what link 0 got back.
    pub fn gcs(&mut self, msg: MavMessage) -> Vec<MavMessage> {
        self.gcs_crossing(msg, None)
    }

    /// `msg` from the ground station on link 0 while `crossing` (from the guidance, if any) is
    /// on its way: the autopilot takes both before the guidance hears anything `msg` caused.
    /// What link 0 got back for `msg`.
    pub fn gcs_crossing(
        &mut self,
        msg: MavMessage,
        crossing: Option<MavMessage>,
    ) -> Vec<MavMessage> {
        let outs = self.b.send_from(0, GCS, msg);
        let back: Vec<MavMessage> = outs
            .iter()
            .filter(|o| o.dest.includes(0))
            .map(|o| o.msg.clone())
            .collect();
        let mut hops = self.route(outs);
        if let Some(c) = crossing {
            let more = self.b.send_from(1, COMPANION, c);
            hops.extend(self.route(more));
        }
        self.flow(hops);
        back
    }

    /// COMMAND_LONG from the ground station to the autopilot: the ACK's result.
    pub fn command(&mut self, cmd: MavCmd, p: [f32; 7]) -> MavResult {
        self.send_command(Command { cmd, params: p })
    }

    /// The ground station's command `c` to the autopilot: the ACK's result.
    pub fn send_command(&mut self, c: Command) -> MavResult {
        let back = self.gcs(c.to((1, 1)));
        back.iter()
            .find_map(|m| match m {
                MavMessage::COMMAND_ACK(a) if a.command == c.cmd => Some(a.result),
                _ => None,
            })
            .expect("a COMMAND_ACK")
    }

    /// DO_SET_MODE `mode` (Rover numbers), as the runner's ground station sends it.
    pub fn mode(&mut self, mode: u32) -> MavResult {
        self.send_command(Command::set_mode(mode))
    }

    /// Arms, as the runner's ground station does.
    pub fn arm(&mut self) {
        assert_eq!(
            self.send_command(Command::arm()),
            MavResult::MAV_RESULT_ACCEPTED
        );
    }

    /// One physics step, and the guidance's timer.
    pub fn step(&mut self) {
        let h = self.b.ap.step_us() as f64 * 1e-6;
        self.b.wall_s += h / self.b.cfg.vehicle.speedup;
        let wall = self.b.wall_s;
        let outs = self.b.ap.step();
        let mut hops = self.route(outs);
        let timer_outs = self.b.ap.on_timer(wall);
        hops.extend(self.route(timer_outs));
        hops.extend(self.g.on_timer(wall).into_iter().map(Hop::ToVehicle));
        self.flow(hops);
    }

    /// Steps until `done` holds (checked after every step), at most `max_s` of vehicle time:
    /// the vehicle time then, or `None`.
    pub fn run_until(&mut self, max_s: f64, mut done: impl FnMut(&Duo) -> bool) -> Option<f64> {
        let end = self.b.ap.tau_us() + (max_s * 1e6).round() as u64;
        while self.b.ap.tau_us() < end {
            self.step();
            if done(self) {
                return Some(self.b.tau_s());
            }
        }
        None
    }

    /// The last MISSION_CURRENT the ground station heard.
    pub fn gcs_current(&self) -> Option<MISSION_CURRENT_DATA> {
        self.gcs_heard.iter().rev().find_map(|m| match m {
            MavMessage::MISSION_CURRENT(c) => Some(c.clone()),
            _ => None,
        })
    }

    /// Uploads `items` (item 0 first, home) to the autopilot as a ground station does: the
    /// final MISSION_ACK's result.
    pub fn upload(&mut self, items: &[MISSION_ITEM_INT_DATA]) -> MavMissionResult {
        let mut back = self.gcs(mission_count((1, 1), items.len() as u16));
        loop {
            #[allow(deprecated)]
            let next = back.iter().find_map(|m| match m {
                MavMessage::MISSION_REQUEST(r) => Some(Err(r.seq)),
                MavMessage::MISSION_ACK(a) => Some(Ok(a.mavtype)),
                _ => None,
            });
            match next.expect("a request or the final ACK") {
                Ok(result) => return result,
                Err(seq) => {
                    let mut it = items[seq as usize].clone();
                    it.seq = seq;
                    back = self.gcs(MavMessage::MISSION_ITEM_INT(it));
                }
            }
        }
    }

    /// A mission item at model point `p` (frame GLOBAL_RELATIVE_ALT_INT), to the autopilot.
    #[allow(deprecated)]
    pub fn item(&self, cmd: MavCmd, p: [f64; 2], p1: f32) -> MISSION_ITEM_INT_DATA {
        let (lat, lon) = self.b.cfg.frames.model_to_global(p);
        MISSION_ITEM_INT_DATA {
            command: cmd,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            x: (lat * 1e7).round() as i32,
            y: (lon * 1e7).round() as i32,
            param1: p1,
            target_system: 1,
            target_component: 1,
            autocontinue: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            ..Default::default()
        }
    }

    /// Item 0 as MAVProxy saves it (home; its content is not used).
    pub fn home_placeholder(&self) -> MISSION_ITEM_INT_DATA {
        let mut h = self.item(MavCmd::MAV_CMD_NAV_WAYPOINT, self.b.cfg.scenario.start, 0.0);
        h.frame = MavFrame::MAV_FRAME_GLOBAL;
        h.current = 1;
        h
    }

    /// The boat's position, model frame.
    pub fn pos(&self) -> [f64; 2] {
        self.b.cfg.frames.ned_to_model(self.b.ned())
    }

    /// The boat's distance from model point `p` (m).
    pub fn dist_m(&self, p: [f64; 2]) -> f64 {
        let q = self.pos();
        self.b.cfg.frames.len_scale_m * (q[0] - p[0]).hypot(q[1] - p[1])
    }
}

/// The default config in still water, booting at model point `start`.
pub fn still_at(start: [f64; 2]) -> Config {
    let mut c = super::bench::still_water(Config::default());
    c.scenario.start = start;
    c
}
