//! A vehicle that reboots (its `time_boot_ms` goes back) is re-synchronised: the guidance
//! says so, drops every vehicle-time mark of the old boot and plans at once from the first
//! report of the new one, instead of waiting for the old boot's next due time.

mod common;

use common::{frame, from_gcs, loiter_item, mission_count};
use flowguide_config::Config;
use flowguide_core::mpc::NoClock;
use flowguide_guidance::{Guidance, Inline};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;

type G = Inline<flowguide_core::flow::Flow>;

fn from_vehicle(msg: MavMessage) -> flowguide_mavlink::codec::Frame {
    frame(1, 1, msg)
}

fn heartbeat_armed_guided() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 15,
        mavtype: MavType::MAV_TYPE_SURFACE_BOAT,
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            | MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// The vehicle at model (1.0, 0.5): 50 m north, 100 m east of the origin.
fn position(time_boot_ms: u32) -> MavMessage {
    MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
        time_boot_ms,
        x: 50.0,
        y: 100.0,
        ..Default::default()
    })
}

fn texts(out: &[MavMessage]) -> Vec<String> {
    out.iter()
        .filter_map(|m| match m {
            MavMessage::STATUSTEXT(s) => Some(flowguide_mavlink::out::text_of(&s.text[..])),
            _ => None,
        })
        .collect()
}

fn start_mission(g: &mut G) {
    let send = |g: &mut G, m: MavMessage| g.on_frame(&from_gcs(m), 0.0);
    send(g, mission_count(1));
    send(g, loiter_item(0, 500_000, 500_000));
    let out = send(
        g,
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_MISSION_START,
            target_system: 1,
            target_component: 191,
            ..Default::default()
        }),
    );
    assert!(
        texts(&out).iter().any(|t| t.contains("mission started")),
        "{out:?}"
    );
}

#[test]
fn a_rebooted_vehicle_is_resynchronised_and_planned_for_at_once() {
    let cfg = Config::default();
    let mut g = Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    );
    start_mission(&mut g);
    g.on_frame(&from_vehicle(heartbeat_armed_guided()), 0.0);
    // 100 s of vehicle time at 5 Hz: a plan every dt T_s = 8 s.
    for k in 0..500u32 {
        g.on_frame(&from_vehicle(position(200_000 + 200 * k)), 0.0);
    }
    let before = g.stats();
    assert!(before.solves >= 12, "{before:?}");
    assert_eq!(before.clock_resets, 0);

    // Reboot: the clock starts again near zero.
    let out = g.on_frame(&from_vehicle(position(400)), 0.0);
    let t = texts(&out);
    assert!(t.iter().any(|s| s.contains("clock went back")), "{t:?}");
    let after = g.stats();
    assert_eq!(after.clock_resets, 1);
    assert_eq!(
        after.solves,
        before.solves + 1,
        "plans at the first report of the new boot"
    );
    let sp = out.iter().find_map(|m| match m {
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) => Some(s.time_boot_ms),
        _ => None,
    });
    assert_eq!(
        sp,
        Some(400),
        "the setpoint is stamped in the new boot's time"
    );
    // And it keeps planning on the new clock, one solve per 8 s.
    for k in 1..=200u32 {
        g.on_frame(&from_vehicle(position(400 + 200 * k)), 0.0);
    }
    assert_eq!(g.stats().solves, after.solves + 5, "{:?}", g.stats());
    assert_eq!(g.stats().clock_resets, 1);
}
