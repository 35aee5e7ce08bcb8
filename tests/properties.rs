//! Property tests: the MPC's control is finite and inside its bounds from any state, time and
//! horizon; a forced solver failure falls back; the frame decoder, the guidance's mission /
//! parameter / command handling and the config loader take any input without a panic, and
//! every message the guidance sends back is finite; any payload of any message id frames as
//! one raw frame, byte for byte, whose target read from its bytes is the decoded one.
//!
//! Case counts are small here (the README's test command); `scripts/fuzz` runs the same
//! properties with `FLOWGUIDE_PROPTEST_CASES` cases each. Real frames seed the mutation
//! tests: `tests/data/corpus/*.bin`, one datagram per message type from a recorded mission,
//! and frames made with pymavlink 2.4.49 that this dialect routes but cannot all decode:
//! commands outside MAV_CMD (12345, 65000) and ArduPilot's DO_SEND_BANNER, a COMMAND_INT in
//! frame 77, BATTERY_STATUS with battery_function 250, ArduPilot's AUTOPILOT_VERSION_REQUEST,
//! a payload cut to one byte, a signed command, and a message id no dialect defines.

mod common;

use flowguide_config::Config;
use flowguide_core::flow::{Domain, DoubleGyre, FlowField, Hess2, Mat2, Vec2};
use flowguide_core::mpc::{
    Controller, FallbackReason, Mode, MpcSettings, NoClock, PlanStatus, SolveFailure, Thrust,
};
use flowguide_guidance::{Guidance, Inline};
use flowguide_mavlink::codec::{
    decode, decode_raw, encode, encode_raw, parse, DecodeStats, RawMessage,
};
use flowguide_mavlink::route::Target;
use flowguide_mavlink::{catalog, command};
use flowguide_mavlink::{MavMessage, MavlinkVersion};
use mavlink::{MavHeader, Message};
use proptest::prelude::*;

/// Slack on the thrust bound (the solver's interior-point tolerance).
const BOUND_SLACK: f64 = 1e-7;

/// `default` cases, or `FLOWGUIDE_PROPTEST_CASES` (for the long runs of `scripts/fuzz`).
fn cases(default: u32) -> ProptestConfig {
    let n = std::env::var("FLOWGUIDE_PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default);
    ProptestConfig::with_cases(n)
}

/// The seed corpus: `(message id, payload)` of each recorded datagram.
fn corpus() -> Vec<(u32, Vec<u8>)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/corpus");
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let b = std::fs::read(e.unwrap().path()).unwrap();
        // MAVLink 2: magic, len, incompat, compat, seq, sys, comp, msgid (3 bytes), payload.
        assert_eq!(b[0], 0xFD, "the corpus holds MAVLink 2 frames");
        let len = b[1] as usize;
        let id = u32::from_le_bytes([b[7], b[8], b[9], 0]);
        out.push((id, b[10..10 + len].to_vec()));
    }
    out.sort();
    out
}

fn inside(u: Vec2, s: &MpcSettings) -> bool {
    let lim = s.umax * (1.0 + BOUND_SLACK) + BOUND_SLACK;
    match s.thrust {
        Thrust::Box => u[0].abs() <= lim && u[1].abs() <= lim,
        Thrust::Round => u[0].hypot(u[1]) <= lim,
    }
}

fn settings(horizon: f64, r_over_q: f64, rti: bool, round: bool) -> MpcSettings {
    let mut s = MpcSettings {
        horizon,
        r_over_q,
        ..Default::default()
    };
    s.mode = if rti { Mode::Rti } else { Mode::Sqp };
    s.thrust = if round { Thrust::Round } else { Thrust::Box };
    s.validate().unwrap();
    s
}

/// The double gyre returning NaN everywhere: every solve must fail.
#[derive(Clone)]
struct NanFlow(DoubleGyre);

impl FlowField for NanFlow {
    fn velocity(&self, _p: Vec2, _t: f64) -> Vec2 {
        [f64::NAN, f64::NAN]
    }
    fn velocity_jacobian(&self, p: Vec2, t: f64) -> (Vec2, Mat2) {
        ([f64::NAN; 2], self.0.velocity_jacobian(p, t).1)
    }
    fn velocity_jacobian_hessian(&self, p: Vec2, t: f64) -> (Vec2, Mat2, Hess2) {
        let (_, j, h) = self.0.velocity_jacobian_hessian(p, t);
        ([f64::NAN; 2], j, h)
    }
    fn domain(&self) -> Domain {
        self.0.domain()
    }
    fn max_speed(&self) -> f64 {
        self.0.max_speed()
    }
}

proptest! {
    #![proptest_config(cases(48))]

    #[test]
    fn the_control_is_finite_and_bounded_from_anywhere(
        x in 0.0f64..2.0, y in 0.0f64..1.0, t in 0.0f64..100.0,
        horizon in 0.2f64..6.0, log_rq in -2.0f64..2.0, rti: bool, round: bool,
        gx in 0.05f64..1.95, gy in 0.05f64..0.95,
    ) {
        let s = settings(horizon, 10f64.powf(log_rq), rti, round);
        let flow = DoubleGyre::default();
        let mut ctl = Controller::new(&s, [gx, gy]);
        // Twice: cold, then warm-started one step later from where the plan said.
        let p = ctl.plan(&flow, [x, y], t, &NoClock);
        prop_assert!(p.u.iter().all(|u| u[0].is_finite() && u[1].is_finite()));
        prop_assert!(p.u.iter().all(|&u| inside(u, &s)), "{:?}", p.u);
        let next = p.x[1];
        let q = ctl.plan(&flow, next, t + s.dt, &NoClock);
        prop_assert!(q.u.iter().all(|&u| inside(u, &s) && u[0].is_finite() && u[1].is_finite()));
    }

    #[test]
    fn a_forced_solver_failure_falls_back_to_a_finite_bounded_control(
        x in 0.0f64..2.0, y in 0.0f64..1.0, t in 0.0f64..100.0, horizon in 0.2f64..6.0, round: bool,
    ) {
        let s = settings(horizon, 2.0, false, round);
        let good = DoubleGyre::default();
        let mut ctl = Controller::new(&s, [0.5, 0.5]);
        ctl.plan(&good, [x, y], t, &NoClock);
        let p = ctl.plan(&NanFlow(good), [x, y], t + s.dt, &NoClock);
        prop_assert!(
            matches!(
                p.status,
                PlanStatus::Fallback(FallbackReason { failure: SolveFailure::NonFiniteModel, .. })
            ),
            "{:?}",
            p.status
        );
        let u = p.first_control();
        prop_assert!(u[0].is_finite() && u[1].is_finite() && inside(u, &s));
    }

    #[test]
    fn any_bytes_decode_without_a_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let mut stats = DecodeStats::default();
        let frames = decode(&bytes, &mut stats);
        prop_assert_eq!(frames.len() as u64, stats.frames - stats.unknown - stats.undecodable);
    }

    #[test]
    fn a_mutated_valid_datagram_decodes_without_a_panic(
        flips in proptest::collection::vec((0usize..200, any::<u8>()), 1..8),
        cut in 0usize..200,
    ) {
        let h = MavHeader { system_id: 255, component_id: 190, sequence: 7 };
        let msg = MavMessage::PARAM_SET(flowguide_mavlink::dialect::PARAM_SET_DATA::default());
        let mut b = encode(MavlinkVersion::V2, h, &msg);
        b.extend(encode(MavlinkVersion::V1, h, &msg));
        for (i, v) in flips {
            let n = b.len();
            b[i % n] = v;
        }
        b.truncate(cut.max(1).min(b.len()));
        let mut stats = DecodeStats::default();
        let _ = decode(&b, &mut stats);
    }

    #[test]
    fn any_toml_text_loads_or_is_refused_without_a_panic(text in "\\PC{0,200}") {
        if let Ok(cfg) = Config::from_toml_str(&text, "prop") {
            let _ = cfg.validate();
        }
    }

    #[test]
    fn any_section_values_load_or_are_refused_without_a_panic(
        section in prop::sample::select(vec!["mpc", "flow", "scenario", "vehicle", "frames", "guidance"]),
        key in prop::sample::select(vec!["horizon", "dt", "umax", "omega", "start", "duration",
                                         "speedup", "len_scale_m", "state_dir", "r_over_q", "t0"]),
        value in prop::sample::select(vec!["0", "-1", "1e308", "nan", "inf", "\"x\"", "[1.0, 2.0]", "[]", "true", "0.1"]),
    ) {
        let text = format!("[{section}]\n{key} = {value}\n");
        if let Ok(cfg) = Config::from_toml_str(&text, "prop") {
            let _ = cfg.validate();
        }
    }
}

proptest! {
    #![proptest_config(cases(256))]

    #[test]
    fn any_payload_of_any_message_frames_and_routes_byte_for_byte(
        k in any::<prop::sample::Index>(),
        payload in proptest::collection::vec(any::<u8>(), 0..=255),
        unknown_id in 0x1_0000u32..0x100_0000,
        pick_unknown in 0u8..8,
    ) {
        let ids = catalog::ids();
        let msgid = if pick_unknown == 0 { unknown_id } else { ids[k.index(ids.len())] };
        let bytes = encode_raw(MavHeader { system_id: 255, component_id: 190, sequence: 1 },
                               &RawMessage { msgid, payload });
        let mut stats = DecodeStats::default();
        let raw = decode_raw(&bytes, &mut stats);
        prop_assert_eq!(raw.len(), 1);
        prop_assert_eq!(&raw[0].raw, &bytes);
        prop_assert_eq!(stats.corrupt(), 0);
        let target = raw[0].target();
        let cmd = command::read(&raw[0]);
        match parse(raw[0].clone(), &mut stats) {
            Ok(f) => {
                prop_assert_eq!(target, Target::of(&f.msg));
                if let (Some(c), MavMessage::COMMAND_LONG(d)) = (cmd, &f.msg) {
                    prop_assert_eq!(c.command, d.command as u16);
                }
            }
            Err(_) => prop_assert_eq!(stats.unknown + stats.undecodable, 1),
        }
    }
}

/// Message ids the guidance handles or routes: mission protocol, parameters, commands, modes,
/// heartbeats and position reports.
const IDS: &[u32] = &[
    0, 11, 20, 21, 23, 32, 39, 40, 41, 43, 44, 45, 51, 73, 75, 76, 86,
];

fn message(id: u32, payload: &[u8]) -> Option<MavMessage> {
    MavMessage::parse(MavlinkVersion::V2, id, payload).ok()
}

proptest! {
    #![proptest_config(cases(64))]

    #[test]
    fn the_guidance_answers_any_message_sequence_with_finite_messages(
        seq in proptest::collection::vec(
            (prop::sample::select(IDS), proptest::collection::vec(any::<u8>(), 0..64),
             prop::sample::select(vec![(255u8, 190u8), (1, 1), (1, 191), (7, 1), (255, 0)])),
            1..40),
    ) {
        let msgs = seq.into_iter().filter_map(|(id, p, from)| Some((message(id, &p)?, from)));
        feed(msgs)?;
    }

    #[test]
    fn mutated_corpus_frames_are_answered_with_finite_messages(
        picks in proptest::collection::vec(
            (any::<prop::sample::Index>(), proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..6),
             prop::sample::select(vec![(255u8, 190u8), (1, 1)])),
            1..40),
    ) {
        let c = corpus();
        let msgs = picks.into_iter().filter_map(|(k, flips, from)| {
            let (id, mut payload) = c[k.index(c.len())].clone();
            for (i, v) in flips {
                let n = payload.len().max(1);
                if let Some(b) = payload.get_mut(i.index(n)) {
                    *b = v;
                }
            }
            Some((message(id, &payload)?, from))
        });
        feed(msgs)?;
    }
}

/// Feeds `msgs` to a fresh guidance, 0.3 s of wall time apart; every reply must encode, stay
/// bounded in number, and carry no NaN in a setpoint.
fn feed(msgs: impl Iterator<Item = (MavMessage, (u8, u8))>) -> Result<(), TestCaseError> {
    let cfg = Config::default();
    let mut g = Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    );
    let mut now = 0.0;
    for (msg, (sys, comp)) in msgs {
        let f = common::frame(sys, comp, msg);
        now += 0.3;
        let mut out = g.on_frame(&f, now);
        out.extend(g.on_timer(now));
        prop_assert!(out.len() < 1000, "{} messages for one frame", out.len());
        for m in &out {
            let _ = encode(MavlinkVersion::V2, MavHeader::default(), m);
            if let MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) = m {
                prop_assert!(s.vx.is_finite() && s.vy.is_finite(), "{s:?}");
            }
        }
    }
    Ok(())
}

#[test]
fn each_corpus_file_is_one_frame_and_the_recorded_ones_decode() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/corpus");
    let mut decoded = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let bytes = std::fs::read(&p).unwrap();
        let mut stats = DecodeStats::default();
        let raw = decode_raw(&bytes, &mut stats);
        assert_eq!(raw.len(), 1, "{}", p.display());
        assert_eq!(raw[0].raw, bytes, "{}", p.display());
        decoded += decode(&bytes, &mut stats).len();
    }
    // The recorded mission's 19 message types, ArduPilot's two, the truncated and the signed.
    assert_eq!(decoded, 23);
    assert_eq!(corpus().len(), 28);
}
