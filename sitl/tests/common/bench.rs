//! The vehicle's autopilot driven directly: no sockets, no clock; frames in, messages out,
//! vehicle time by physics steps and wall time set by the test.

use flowguide_config::Config;
use flowguide_core::flow::Flow;
use flowguide_mavlink::codec::{decode, encode, DecodeStats, Frame};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::{MavMessage, MavlinkVersion};
use flowguide_mission::MissionItem;
use flowguide_sitl::mission_run::gcs::{Command, GCS_COMP, GCS_SYS};
use flowguide_vehicle::autopilot::Autopilot;
use flowguide_vehicle::outbox::Out;
use mavlink::MavHeader;

/// The ground station's identity (QGroundControl's and the runner's).
pub const GCS: (u8, u8) = (GCS_SYS, GCS_COMP);

/// `msg` as a frame from `from`.
pub fn frame(from: (u8, u8), msg: MavMessage) -> Frame {
    let h = MavHeader {
        system_id: from.0 as u32,
        component_id: from.1,
        sequence: 0,
    };
    let bytes = encode(MavlinkVersion::V2, h, &msg);
    decode(&bytes, &mut DecodeStats::default()).remove(0)
}

/// An autopilot with a ground-station link (0) and a companion link (1).
pub struct Bench {
    pub ap: Autopilot<Flow>,
    pub cfg: Config,
    /// Wall time (s) passed to the autopilot.
    pub wall_s: f64,
}

/// Still water: the double gyre with amplitude 0.
pub fn still_water(mut cfg: Config) -> Config {
    if let Some(g) = cfg.flow.model_mut().and_then(|f| f.as_double_gyre_mut()) {
        g.amplitude = 0.0;
    }
    cfg
}

impl Bench {
    pub fn new(cfg: Config) -> Self {
        Self::with_items(cfg, Vec::new())
    }

    /// With `items` stored (as after a restart).
    pub fn with_items(cfg: Config, items: Vec<MissionItem>) -> Self {
        let flow = cfg.flow.model().expect("a core model").clone();
        let vcfg = cfg.vehicle_config();
        let ap = Autopilot::new(flow, &vcfg, 2, 1, 1_700_000_000_000_000, items, 8.0);
        Self {
            ap,
            cfg,
            wall_s: 0.0,
        }
    }

    /// `msg` from `from` on `link`: everything sent in answer.
    pub fn send_from(&mut self, link: usize, from: (u8, u8), msg: MavMessage) -> Vec<Out> {
        self.ap.on_frame(link, &frame(from, msg), self.wall_s)
    }

    /// `msg` from the ground station on link 0: what link 0 gets back.
    pub fn gcs(&mut self, msg: MavMessage) -> Vec<MavMessage> {
        on_link(&self.send_from(0, GCS, msg), 0)
    }

    /// COMMAND_LONG from the ground station: the ACK's result, and the rest link 0 got.
    pub fn command(&mut self, cmd: MavCmd, p: [f32; 7]) -> (MavResult, Vec<MavMessage>) {
        self.send_command(Command { cmd, params: p })
    }

    /// The ground station's command `c` to the autopilot: the ACK's result, and the rest link
    /// 0 got.
    pub fn send_command(&mut self, c: Command) -> (MavResult, Vec<MavMessage>) {
        let out = self.gcs(c.to((1, 1)));
        split_ack(c.cmd, out)
    }

    /// COMMAND_INT from the ground station.
    pub fn command_int(
        &mut self,
        cmd: MavCmd,
        frame: MavFrame,
        p: [f32; 4],
        x: i32,
        y: i32,
    ) -> (MavResult, Vec<MavMessage>) {
        let out = self.gcs(MavMessage::COMMAND_INT(COMMAND_INT_DATA {
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            x,
            y,
            z: 0.0,
            command: cmd,
            target_system: 1,
            target_component: 1,
            frame,
            current: 0,
            autocontinue: 0,
        }));
        split_ack(cmd, out)
    }

    /// DO_SET_MODE `mode` (Rover numbers), as the runner's ground station sends it.
    pub fn mode(&mut self, mode: u32) -> MavResult {
        self.send_command(Command::set_mode(mode)).0
    }

    /// Arms, as the runner's ground station does.
    pub fn arm(&mut self) {
        let r = self.send_command(Command::arm());
        assert_eq!(r.0, MavResult::MAV_RESULT_ACCEPTED);
    }

    /// Vehicle time (s).
    pub fn tau_s(&self) -> f64 {
        self.ap.tau_us() as f64 * 1e-6
    }

    /// One physics step of `h` vehicle seconds, wall time following at the speedup, then the
    /// protocol timers at the new wall time (as the runner's clock tick does): what was sent.
    fn tick(&mut self, h: f64) -> Vec<Out> {
        self.wall_s += h / self.cfg.vehicle.speedup;
        let mut out = self.ap.step();
        out.extend(self.ap.on_timer(self.wall_s));
        out
    }

    /// Runs `vehicle_s` of vehicle time (wall time follows at the speedup): everything sent.
    pub fn run_for(&mut self, vehicle_s: f64) -> Vec<Out> {
        let end = self.ap.tau_us() + (vehicle_s * 1e6).round() as u64;
        let mut out = Vec::new();
        let h = self.ap.step_us() as f64 * 1e-6;
        while self.ap.tau_us() < end {
            out.extend(self.tick(h));
        }
        out
    }

    /// Runs until something sent satisfies `want` (at most `max_s` of vehicle time): the
    /// vehicle time then and the message. `want` sees every message of every step run.
    pub fn run_until(
        &mut self,
        max_s: f64,
        mut want: impl FnMut(&Out) -> bool,
    ) -> Option<(f64, MavMessage)> {
        let end = self.ap.tau_us() + (max_s * 1e6).round() as u64;
        let h = self.ap.step_us() as f64 * 1e-6;
        while self.ap.tau_us() < end {
            let mut found = None;
            for o in self.tick(h) {
                if want(&o) && found.is_none() {
                    found = Some(o.msg);
                }
            }
            if let Some(m) = found {
                return Some((self.tau_s(), m));
            }
        }
        None
    }

    /// The vehicle's position, LOCAL_NED m.
    pub fn ned(&self) -> flowguide_core::frames::Ned {
        self.ap.v.boat.ned()
    }
}

/// The messages of `out` that go to `link`.
pub fn on_link(out: &[Out], link: usize) -> Vec<MavMessage> {
    out.iter()
        .filter(|o| o.dest.includes(link))
        .map(|o| o.msg.clone())
        .collect()
}

fn split_ack(cmd: MavCmd, out: Vec<MavMessage>) -> (MavResult, Vec<MavMessage>) {
    let mut result = None;
    let mut rest = Vec::new();
    for m in out {
        match m {
            MavMessage::COMMAND_ACK(a) if a.command == cmd && result.is_none() => {
                assert_eq!(
                    (a.target_system, a.target_component),
                    GCS,
                    "ACK to the sender"
                );
                result = Some(a.result);
            }
            m => rest.push(m),
        }
    }
    (result.expect("a COMMAND_ACK"), rest)
}

/// The texts of the STATUSTEXTs among `msgs`.
pub fn texts(msgs: &[MavMessage]) -> Vec<String> {
    msgs.iter()
        .filter_map(|m| match m {
            MavMessage::STATUSTEXT(s) => Some(flowguide_mavlink::out::text_of(&s.text[..])),
            _ => None,
        })
        .collect()
}
