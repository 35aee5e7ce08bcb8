//! Parameter and mission messages to every component (target component 0, as DroneKit sends
//! all of them) are the autopilot's to answer: the guidance stays silent and keeps its own
//! mission, and answers the same messages addressed to component 191.

mod common;

use common::{frame, loiter_item, mission_count};
use flowguide_config::Config;
use flowguide_core::mpc::NoClock;
use flowguide_guidance::{Guidance, Inline};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;

type G = Inline<flowguide_core::flow::Flow>;

fn send(g: &mut G, msg: MavMessage) -> Vec<MavMessage> {
    g.on_frame(&frame(255, 0, msg), 0.0)
}

fn requests(comp: u8) -> Vec<MavMessage> {
    vec![
        MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: comp,
        }),
        MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: 0,
            target_system: 1,
            target_component: comp,
            param_id: "".into(),
        }),
        MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: comp,
            ..Default::default()
        }),
        #[allow(deprecated)]
        MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
            seq: 0,
            target_system: 1,
            target_component: comp,
            ..Default::default()
        }),
    ]
}

fn to_component(mut msg: MavMessage, comp: u8) -> MavMessage {
    match &mut msg {
        MavMessage::MISSION_COUNT(c) => c.target_component = comp,
        MavMessage::MISSION_CLEAR_ALL(c) => c.target_component = comp,
        _ => unreachable!(),
    }
    msg
}

#[test]
fn broadcast_parameter_and_mission_messages_are_left_to_the_autopilot() {
    let cfg = Config::default();
    let mut g = Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    );
    // The guidance's own one-item mission, uploaded to component 191.
    assert!(!send(&mut g, mission_count(1)).is_empty());
    let ack = send(&mut g, loiter_item(0, 5000, 5000));
    assert!(ack.iter().any(|m| matches!(m, MavMessage::MISSION_ACK(a)
        if a.mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION
            && a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED)));

    for msg in requests(0) {
        assert!(send(&mut g, msg.clone()).is_empty(), "answered {msg:?}");
    }
    let clear = MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        ..Default::default()
    });
    for msg in [to_component(mission_count(3), 0), clear.clone()] {
        assert!(send(&mut g, msg.clone()).is_empty(), "answered {msg:?}");
    }

    // Addressed to it, each is answered, and its mission is still there.
    for msg in requests(191) {
        assert!(
            !send(&mut g, msg.clone()).is_empty(),
            "no answer to {msg:?}"
        );
    }
    let count = send(&mut g, requests(191)[2].clone());
    assert!(matches!(&count[..], [MavMessage::MISSION_COUNT(c)] if c.count == 1));
    assert!(!send(&mut g, to_component(clear, 191)).is_empty());
}
