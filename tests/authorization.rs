//! Authorization is default deny. Every write the guidance obeys is in its allow-list and is
//! obeyed from a trusted ground station only; a message addressed to the guidance that is in
//! no list is refused from everyone (counted), so a write nobody listed is never obeyed from a
//! stranger. Broadcasts in no list, and other stations' reports, are not the guidance's
//! business: ignored, not counted.

mod common;

use std::collections::BTreeSet;

use common::{frame, loiter_item, mission_count, mission_start};
use flowguide_config::Config;
use flowguide_core::mpc::NoClock;
use flowguide_guidance::authorize::{READS, VEHICLE_REPORTS, WRITES};
use flowguide_guidance::saved::SavedMission;
use flowguide_guidance::{Guidance, GuidanceConfig, GuidanceStats, Inline};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::text_of;
use flowguide_mavlink::MavMessage;
use mavlink::Message;

type G = Inline<flowguide_core::flow::Flow>;

/// Not in `guidance.trusted_gcs` (default `[255]`).
const STRANGER: u8 = 42;
const TRUSTED: u8 = 255;
const GCS_COMP: u8 = 190;

fn guidance() -> G {
    let cfg = Config::default();
    Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    )
}

fn send(g: &mut G, sys: u8, msg: MavMessage) -> Vec<MavMessage> {
    g.on_frame(&frame(sys, GCS_COMP, msg), 0.0)
}

/// A guidance holding a two-item mission from the trusted station.
fn with_mission() -> G {
    let mut g = guidance();
    send(&mut g, TRUSTED, mission_count(2));
    send(&mut g, TRUSTED, loiter_item(0, 500_000, 500_000));
    let out = send(&mut g, TRUSTED, loiter_item(1, 500_000, 1_500_000));
    assert!(accepted(&out), "{out:?}");
    g
}

/// What a write could change, as seen from outside.
fn state(g: &G) -> (GuidanceConfig, SavedMission) {
    (g.config().clone(), g.mission().saved())
}

fn accepted(out: &[MavMessage]) -> bool {
    out.iter().any(|m| match m {
        MavMessage::MISSION_ACK(a) => a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED,
        MavMessage::COMMAND_ACK(a) => a.result == MavResult::MAV_RESULT_ACCEPTED,
        _ => false,
    })
}

fn refusals(s: GuidanceStats) -> (u64, u64, u64) {
    (s.untrusted_refused, s.unsigned_refused, s.unlisted_refused)
}

/// One listed write: the guidance it is sent to, the message, and how obeying it shows.
struct Write {
    setup: fn() -> G,
    msg: MavMessage,
    obeyed: fn(&[MavMessage], &G) -> bool,
}

#[allow(deprecated)] // MISSION_SET_CURRENT is deprecated but still sent by older GCSs.
fn writes() -> Vec<Write> {
    let command_long = |command| {
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command,
            target_system: 1,
            target_component: 191,
            ..Default::default()
        })
    };
    // A station in the middle of the flow domain (model (1.0, 0.5)).
    let (lat, lon) = flowguide_core::frames::ModelFrame::default().model_to_global([1.0, 0.5]);
    vec![
        Write {
            setup: guidance,
            msg: MavMessage::PARAM_SET(PARAM_SET_DATA {
                param_value: 7.0,
                target_system: 1,
                target_component: 191,
                param_id: "MPC_HORIZON".into(),
                param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
            }),
            obeyed: |_, g| g.config().mpc.horizon == 7.0,
        },
        Write {
            setup: guidance,
            msg: mission_count(1),
            obeyed: |out, _| {
                out.iter()
                    .any(|m| matches!(m, MavMessage::MISSION_REQUEST_INT(r) if r.seq == 0))
            },
        },
        Write {
            setup: || {
                let mut g = guidance();
                send(&mut g, TRUSTED, mission_count(1));
                g
            },
            msg: loiter_item(0, 500_000, 500_000),
            obeyed: |out, g| accepted(out) && g.mission().items().len() == 1,
        },
        Write {
            setup: with_mission,
            msg: MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
                target_system: 1,
                target_component: 191,
                ..Default::default()
            }),
            obeyed: |out, g| accepted(out) && g.mission().items().is_empty(),
        },
        Write {
            setup: with_mission,
            msg: MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA {
                seq: 1,
                target_system: 1,
                target_component: 191,
            }),
            obeyed: |_, g| g.mission().current == 1,
        },
        Write {
            setup: with_mission,
            msg: command_long(MavCmd::MAV_CMD_MISSION_START),
            obeyed: |out, g| accepted(out) && g.mission().active,
        },
        Write {
            setup: || {
                let mut g = with_mission();
                let start = mission_start();
                assert!(accepted(&send(&mut g, TRUSTED, start)));
                g
            },
            msg: MavMessage::COMMAND_INT(COMMAND_INT_DATA {
                command: MavCmd::MAV_CMD_DO_REPOSITION,
                frame: MavFrame::MAV_FRAME_GLOBAL,
                x: (lat * 1e7).round() as i32,
                y: (lon * 1e7).round() as i32,
                target_system: 1,
                target_component: 191,
                ..Default::default()
            }),
            // A station pauses the started mission.
            obeyed: |out, g| accepted(out) && !g.mission().active,
        },
    ]
}

#[test]
fn every_listed_write_is_refused_from_a_stranger_and_obeyed_from_a_trusted_station() {
    let writes = writes();
    let tried: BTreeSet<u32> = writes.iter().map(|w| w.msg.message_id()).collect();
    let listed: BTreeSet<u32> = WRITES.iter().copied().collect();
    assert_eq!(
        tried, listed,
        "every listed write is tried here, and only those"
    );
    for w in &writes {
        let name = w.msg.message_name();
        let mut g = (w.setup)();
        let before = state(&g);
        let out = send(&mut g, STRANGER, w.msg.clone());
        assert_eq!(
            state(&g),
            before,
            "{name} from a stranger changed the state"
        );
        assert!(!accepted(&out), "{name} from a stranger: {out:?}");
        assert_eq!(refusals(g.stats()), (1, 0, 0), "{name} from a stranger");

        let mut g = (w.setup)();
        let out = send(&mut g, TRUSTED, w.msg.clone());
        assert!(
            (w.obeyed)(&out, &g),
            "{name} from the trusted station: {out:?}"
        );
        assert_eq!(
            refusals(g.stats()),
            (0, 0, 0),
            "{name} from the trusted station"
        );
    }
}

/// Every message of the dialect that can be addressed to component 191 and is in no list,
/// addressed to (1, 191).
fn unlisted() -> Vec<MavMessage> {
    let listed: BTreeSet<u32> = [READS, WRITES, VEHICLE_REPORTS]
        .concat()
        .into_iter()
        .collect();
    (0..=u16::MAX as u32)
        .filter(|id| !listed.contains(id))
        .filter_map(MavMessage::default_message_from_id)
        .filter_map(|mut m| {
            *m.target_system_id_mut()? = 1;
            *m.target_component_id_mut()? = 191;
            Some(m)
        })
        .collect()
}

#[test]
fn a_message_nobody_listed_is_refused_from_a_stranger_and_from_a_trusted_station() {
    let all = unlisted();
    let names: Vec<&str> = all.iter().map(|m| m.message_name()).collect();
    for expected in [
        "MISSION_WRITE_PARTIAL_LIST",
        "PARAM_EXT_SET",
        "MISSION_ITEM",
    ] {
        assert!(names.contains(&expected), "{expected} not among {names:?}");
    }
    for (sys, counted) in [(STRANGER, (1, 0, 0)), (TRUSTED, (0, 0, 1))] {
        for msg in &all {
            let name = msg.message_name();
            let mut g = with_mission();
            let before = state(&g);
            let out = send(&mut g, sys, msg.clone());
            assert_eq!(state(&g), before, "{name} from {sys} changed the state");
            assert!(!accepted(&out), "{name} from {sys}: {out:?}");
            assert_eq!(refusals(g.stats()), counted, "{name} from {sys}");
        }
    }
}

#[test]
fn an_unlisted_write_gets_its_protocols_refusal() {
    let partial = MavMessage::MISSION_WRITE_PARTIAL_LIST(MISSION_WRITE_PARTIAL_LIST_DATA {
        start_index: 0,
        end_index: 1,
        target_system: 1,
        target_component: 191,
        ..Default::default()
    });
    let ack = |out: &[MavMessage]| {
        out.iter()
            .find_map(|m| match m {
                MavMessage::MISSION_ACK(a) => Some(a.mavtype),
                _ => None,
            })
            .unwrap_or_else(|| panic!("no MISSION_ACK in {out:?}"))
    };
    let mut g = with_mission();
    assert_eq!(
        ack(&send(&mut g, STRANGER, partial.clone())),
        MavMissionResult::MAV_MISSION_DENIED
    );
    assert_eq!(
        ack(&send(&mut g, TRUSTED, partial)),
        MavMissionResult::MAV_MISSION_UNSUPPORTED
    );
    let ext = MavMessage::PARAM_EXT_SET(PARAM_EXT_SET_DATA {
        target_system: 1,
        target_component: 191,
        param_id: "MPC_HORIZON".into(),
        ..Default::default()
    });
    let out = send(&mut g, TRUSTED, ext);
    assert!(
        matches!(&out[..], [MavMessage::PARAM_EXT_ACK(a)]
            if a.param_result == ParamAck::PARAM_ACK_FAILED
                && text_of(&a.param_id[..]) == "MPC_HORIZON"),
        "{out:?}"
    );
    assert_eq!(g.config().mpc.horizon, 4.0);
}

#[test]
#[allow(deprecated)] // SET_MODE is deprecated but still what pymavlink and MAVProxy send.
fn unlisted_broadcasts_and_other_stations_reports_are_ignored_uncounted() {
    let mut g = with_mission();
    let before = state(&g);
    let set_mode = MavMessage::SET_MODE(SET_MODE_DATA {
        custom_mode: 15,
        target_system: 1,
        base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    });
    let to_autopilot = MavMessage::MISSION_WRITE_PARTIAL_LIST(MISSION_WRITE_PARTIAL_LIST_DATA {
        target_system: 1,
        target_component: 1,
        ..Default::default()
    });
    let gcs_heartbeat = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
    for sys in [STRANGER, TRUSTED] {
        for msg in [&set_mode, &to_autopilot, &gcs_heartbeat] {
            let out = send(&mut g, sys, msg.clone());
            assert!(out.is_empty(), "{out:?}");
        }
    }
    assert_eq!(state(&g), before);
    assert_eq!(refusals(g.stats()), (0, 0, 0));
}
