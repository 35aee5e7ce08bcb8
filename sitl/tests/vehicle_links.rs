//! What clients expect of an ArduPilot vehicle at connect and after: AUTOPILOT_VERSION with the
//! right capabilities however it is asked for, the telemetry DroneKit's `wait_ready` and
//! MAVSDK's plugins read, parameters with one count and REAL32 values, a MAVLink FTP refusal,
//! TIMESYNC; and telemetry rates kept per link, so a ground station's choices never reach the
//! companion link. Driven without sockets ([`common::bench`]).

// REQUEST_DATA_STREAM, REQUEST_AUTOPILOT_CAPABILITIES and friends are superseded in MAVLink but
// are what MAVProxy, DroneKit and MAVSDK send.
#![allow(deprecated)]

mod common;

use common::bench::{on_link, texts, Bench, GCS};
use flowguide_config::Config;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;
use flowguide_vehicle::outbox::Out;

const GCS_LINK: usize = 0;
const COMPANION_LINK: usize = 1;

fn bench() -> Bench {
    let mut c = Config::default();
    c.scenario.start = [1.0, 0.5];
    Bench::new(c)
}

fn version_of(msgs: &[MavMessage]) -> Option<AUTOPILOT_VERSION_DATA> {
    msgs.iter().find_map(|m| match m {
        MavMessage::AUTOPILOT_VERSION(v) => Some(v.clone()),
        _ => None,
    })
}

#[test]
fn autopilot_version_however_it_is_asked_for() {
    let mut b = bench();
    // MAVSDK: REQUEST_MESSAGE(148); the ACK comes before the message.
    let out = b.gcs(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: 148.0,
        command: MavCmd::MAV_CMD_REQUEST_MESSAGE,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    }));
    assert!(
        matches!(&out[0], MavMessage::COMMAND_ACK(a) if a.result == MavResult::MAV_RESULT_ACCEPTED)
    );
    let v = version_of(&out).expect("AUTOPILOT_VERSION");
    let caps = v.capabilities;
    use MavProtocolCapability as C;
    for c in [
        C::MAV_PROTOCOL_CAPABILITY_MAVLINK2,
        C::MAV_PROTOCOL_CAPABILITY_MISSION_INT,
        C::MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
        C::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED,
        C::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT,
        C::MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT,
        C::MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT,
    ] {
        assert!(caps.contains(c), "{c:?} in {caps:?}");
    }
    assert!(
        !caps.contains(C::MAV_PROTOCOL_CAPABILITY_FTP),
        "no FTP offered"
    );
    assert_eq!(v.flight_sw_version >> 16, 0x0405, "4.5");
    // DroneKit: REQUEST_AUTOPILOT_CAPABILITIES with param1 = 1.
    let (r, rest) = b.command(
        MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
        [1., 0., 0., 0., 0., 0., 0.],
    );
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(version_of(&rest).map(|v| v.capabilities), Some(caps));
    // The old message.
    let out = b.gcs(MavMessage::AUTOPILOT_VERSION_REQUEST(
        AUTOPILOT_VERSION_REQUEST_DATA {
            target_system: 1,
            target_component: 1,
        },
    ));
    assert!(version_of(&out).is_some());
    // PROTOCOL_VERSION, as ArduPilot: FAILED / UNSUPPORTED.
    let (r, _) = b.command(
        MavCmd::MAV_CMD_REQUEST_MESSAGE,
        [300., 0., 0., 0., 0., 0., 0.],
    );
    assert_eq!(r, MavResult::MAV_RESULT_FAILED);
    let (r, _) = b.command(
        MavCmd::MAV_CMD_REQUEST_PROTOCOL_VERSION,
        [1., 0., 0., 0., 0., 0., 0.],
    );
    assert_eq!(r, MavResult::MAV_RESULT_UNSUPPORTED);
}

/// Everything sent on `link` over `s` of vehicle time.
fn heard(b: &mut Bench, s: f64, link: usize) -> Vec<MavMessage> {
    let out: Vec<Out> = b.run_for(s);
    on_link(&out, link)
}

fn count_of(msgs: &[MavMessage], name: &str) -> usize {
    msgs.iter()
        .filter(|m| mavlink::Message::message_name(*m) == name)
        .count()
}

#[test]
fn the_telemetry_dronekit_and_mavsdk_wait_for() {
    let mut b = bench();
    b.run_for(0.1); // past the boot burst
    let msgs = heard(&mut b, 2.0, GCS_LINK);
    for name in [
        "HEARTBEAT",
        "SYS_STATUS",
        "GPS_RAW_INT",
        "ATTITUDE",
        "VFR_HUD",
        "GLOBAL_POSITION_INT",
        "LOCAL_POSITION_NED",
        "MISSION_CURRENT",
        "EKF_STATUS_REPORT",
        "BATTERY_STATUS",
        "SYSTEM_TIME",
    ] {
        assert!(count_of(&msgs, name) >= 1, "{name} missing");
    }
    for m in &msgs {
        match m {
            MavMessage::HEARTBEAT(h) => {
                assert_eq!(h.mavtype, MavType::MAV_TYPE_SURFACE_BOAT);
                assert_eq!(h.autopilot, MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA);
                assert_eq!(h.base_mode.bits(), 65, "MANUAL, disarmed");
            }
            MavMessage::GPS_RAW_INT(g) => {
                assert_eq!(g.fix_type, GpsFixType::GPS_FIX_TYPE_3D_FIX);
                assert!(g.satellites_visible > 5 && g.alt != 0);
            }
            // DroneKit's global_frame stays empty while alt is 0.
            MavMessage::GLOBAL_POSITION_INT(p) => assert!(p.alt != 0 && p.lat != 0),
            // DroneKit's is_armable wants PRED_POS_HORIZ_ABS; ekf_ok POS_HORIZ_ABS.
            MavMessage::EKF_STATUS_REPORT(e) => {
                assert!(e.flags.contains(EkfStatusFlags::EKF_PRED_POS_HORIZ_ABS));
                assert!(e.flags.contains(EkfStatusFlags::EKF_POS_HORIZ_ABS));
                assert!(!e.flags.contains(EkfStatusFlags::EKF_CONST_POS_MODE));
            }
            // MAVSDK's is_armable and global position health.
            MavMessage::SYS_STATUS(s) => {
                let want = MavSysStatusSensor::MAV_SYS_STATUS_PREARM_CHECK
                    | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_GPS;
                assert!(s.onboard_control_sensors_present.contains(want));
                assert!(s.onboard_control_sensors_health.contains(want));
                // No fence and none breached, as ArduPilot's (MAVProxy: "fence breach").
                let fence = MavSysStatusSensor::MAV_SYS_STATUS_GEOFENCE;
                assert!(s.onboard_control_sensors_health.contains(fence));
                assert!(!s.onboard_control_sensors_present.contains(fence));
                assert!(s.battery_remaining > 0 && s.voltage_battery > 0);
            }
            MavMessage::BATTERY_STATUS(s) => {
                assert!(s.voltages[0] > 0 && s.voltages[0] != u16::MAX)
            }
            _ => {}
        }
    }
    // EXTENDED_SYS_STATE only when asked for (MAVSDK's action plugin asks for 1 Hz).
    assert_eq!(count_of(&msgs, "EXTENDED_SYS_STATE"), 0);
    let (r, _) = b.command(
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        [245., 1e6, 0., 0., 0., 0., 0.],
    );
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    let both = b.run_for(2.0);
    assert!(count_of(&on_link(&both, GCS_LINK), "EXTENDED_SYS_STATE") >= 1);
    assert_eq!(
        count_of(&on_link(&both, COMPANION_LINK), "EXTENDED_SYS_STATE"),
        0
    );
    // Home, as MAVProxy polls for it.
    let (r, rest) = b.command(MavCmd::MAV_CMD_GET_HOME_POSITION, [0.; 7]);
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(
        count_of(&rest, "HOME_POSITION") + count_of(&rest, "GPS_GLOBAL_ORIGIN"),
        2
    );
}

#[test]
fn a_ground_stations_rates_never_reach_the_companion_link() {
    let mut b = bench();
    b.run_for(0.1);
    // The ground station turns LOCAL_POSITION_NED off on its link ...
    let (r, _) = b.command(
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        [32., -1., 0., 0., 0., 0., 0.],
    );
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    let out = b.run_for(10.0);
    assert_eq!(count_of(&on_link(&out, GCS_LINK), "LOCAL_POSITION_NED"), 0);
    // ... and the companion still hears it at 5 Hz.
    assert_eq!(
        count_of(&on_link(&out, COMPANION_LINK), "LOCAL_POSITION_NED"),
        50
    );
    // REQUEST_DATA_STREAM, all streams at 4 Hz, as MAVProxy and DroneKit send: that link only.
    let rds = MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
        req_message_rate: 4,
        target_system: 1,
        target_component: 1,
        req_stream_id: MavDataStream::MAV_DATA_STREAM_ALL,
        start_stop: 1,
    });
    b.gcs(rds);
    let out = b.run_for(10.0);
    let gcs = on_link(&out, GCS_LINK);
    let companion = on_link(&out, COMPANION_LINK);
    assert_eq!(
        count_of(&gcs, "LOCAL_POSITION_NED"),
        40,
        "the group rate resets it"
    );
    assert_eq!(count_of(&gcs, "ATTITUDE"), 40);
    assert_eq!(count_of(&companion, "LOCAL_POSITION_NED"), 50);
    assert_eq!(count_of(&companion, "ATTITUDE"), 10);
    // The same through SRn_: SR0_ is the ground station's link, SR1_ the companion's.
    let p = param(&mut b, "SR0_POSITION").expect("SR0_POSITION");
    assert_eq!(p.param_value, 4.0);
    assert_eq!(
        param(&mut b, "SR1_POSITION").map(|p| p.param_value),
        Some(5.0)
    );
    set(&mut b, "SR1_EXTRA1", 2.0);
    let out = b.run_for(10.0);
    assert_eq!(count_of(&on_link(&out, COMPANION_LINK), "ATTITUDE"), 20);
    assert_eq!(count_of(&on_link(&out, GCS_LINK), "ATTITUDE"), 40);
    // GET_MESSAGE_INTERVAL answers per link; an unknown message is DENIED.
    let (_, rest) = b.command(
        MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL,
        [30., 0., 0., 0., 0., 0., 0.],
    );
    assert!(matches!(&rest[0], MavMessage::MESSAGE_INTERVAL(m) if m.interval_us == 250_000));
    let (r, _) = b.command(
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        [9999., 1e6, 0., 0., 0., 0., 0.],
    );
    assert_eq!(r, MavResult::MAV_RESULT_DENIED);
}

fn param(b: &mut Bench, name: &str) -> Option<PARAM_VALUE_DATA> {
    let out = b.gcs(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: name.into(),
    }));
    out.into_iter().find_map(|m| match m {
        MavMessage::PARAM_VALUE(p) => Some(p),
        _ => None,
    })
}

/// PARAM_SET as MAVProxy sends it: what every link hears back.
fn set(b: &mut Bench, name: &str, v: f32) -> (Vec<MavMessage>, Vec<MavMessage>) {
    let out = b.send_from(
        GCS_LINK,
        GCS,
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: v,
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
    );
    (on_link(&out, GCS_LINK), on_link(&out, COMPANION_LINK))
}

#[test]
fn parameters_have_one_count_real32_values_and_sets_go_to_every_link() {
    let mut b = bench();
    let out = b.gcs(MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 0,
    }));
    assert!(
        texts(&out)[0].starts_with("ArduRover V4.5"),
        "the banner first: {out:?}"
    );
    let values: Vec<PARAM_VALUE_DATA> = out
        .into_iter()
        .filter_map(|m| match m {
            MavMessage::PARAM_VALUE(p) => Some(p),
            _ => None,
        })
        .collect();
    let n = values.len();
    assert!(values.iter().all(
        |p| p.param_count as usize == n && p.param_type == MavParamType::MAV_PARAM_TYPE_REAL32
    ));
    let indices: Vec<u16> = values.iter().map(|p| p.param_index).collect();
    assert_eq!(indices, (0..n as u16).collect::<Vec<_>>());
    let name = |p: &PARAM_VALUE_DATA| flowguide_mavlink::out::text_of(&p.param_id[..]);
    let names: Vec<String> = values.iter().map(name).collect();
    for want in [
        "WP_SPEED",
        "WP_RADIUS",
        "LOIT_RADIUS",
        "MIS_DONE_BEHAVE",
        "GUID_TIMEOUT",
        "SR0_EXT_STAT",
        "SR1_EXTRA3",
    ] {
        assert!(names.contains(&want.to_string()), "{want} in {names:?}");
    }
    // DroneKit re-reads by index with an empty name.
    let out = b.gcs(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: 2,
        target_system: 1,
        target_component: 0,
        param_id: "".into(),
    }));
    assert!(
        matches!(&out[0], MavMessage::PARAM_VALUE(p) if p.param_index == 2 && name(p) == names[2])
    );
    // A set is announced on every link (index 65535), with the value as stored.
    let (gcs, companion) = set(&mut b, "WP_RADIUS", 5.0);
    for heard in [&gcs, &companion] {
        assert!(heard.iter().any(|m| matches!(m, MavMessage::PARAM_VALUE(p)
            if name(p) == "WP_RADIUS" && p.param_value == 5.0 && p.param_index == u16::MAX
                && p.param_count as usize == n)));
    }
    assert_eq!(b.ap.v.params.wp_radius_m, 5.0);
    // Faster than the thruster can push: cut to the limit, and the echo says so.
    let (gcs, _) = set(&mut b, "WP_SPEED", 2.0);
    assert!(gcs.iter().any(|m| matches!(m, MavMessage::PARAM_VALUE(p) if name(p) == "WP_SPEED" && p.param_value == 0.125)));
    assert!(
        texts(&gcs).iter().any(|t| t.contains("thrust limit")),
        "{gcs:?}"
    );
    // Refused: the old value, and why.
    let (gcs, _) = set(&mut b, "SIM_SPEEDUP", 1.0);
    assert!(gcs.iter().any(|m| matches!(m, MavMessage::PARAM_VALUE(p) if name(p) == "SIM_SPEEDUP" && p.param_value == 100.0)));
    assert!(texts(&gcs).iter().any(|t| t.contains("read-only")));
    // Unknown: no answer at all, as ArduPilot.
    assert!(set(&mut b, "NO_SUCH_PARAM", 1.0).0.is_empty());
    assert!(param(&mut b, "NO_SUCH_PARAM").is_none());
}

#[test]
fn ftp_is_refused_at_once_and_timesync_is_answered() {
    let mut b = bench();
    let mut payload = [0u8; 251];
    payload[3] = 4; // OpenFileRO, as MAVProxy's parameter fetch begins
    let out = b.send_from(
        GCS_LINK,
        (255, 230),
        MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload,
        }),
    );
    let Some(MavMessage::FILE_TRANSFER_PROTOCOL(n)) = on_link(&out, GCS_LINK).into_iter().next()
    else {
        panic!("a NAK: {out:?}");
    };
    assert_eq!((n.target_system, n.target_component), (255, 230));
    assert_eq!(
        (n.payload[3], n.payload[5]),
        (flowguide_mavlink::ftp::OP_NAK, 4)
    );
    b.run_for(1.0);
    let out = b.gcs(MavMessage::TIMESYNC(TIMESYNC_DATA {
        tc1: 0,
        ts1: 12345,
        target_system: 1,
        target_component: 1,
    }));
    let Some(MavMessage::TIMESYNC(t)) = out.into_iter().next() else {
        panic!("TIMESYNC");
    };
    assert_eq!(t.ts1, 12345);
    assert_eq!(t.tc1, (b.tau_s() * 1e9).round() as i64);
}

#[test]
fn modes_and_arming_as_clients_set_them() {
    let mut b = bench();
    // MAVSDK sends param1 with the armed bit too.
    let (r, rest) = b.command(MavCmd::MAV_CMD_DO_SET_MODE, [129., 15., 0., 0., 0., 0., 0.]);
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    assert!(
        matches!(&rest[0], MavMessage::HEARTBEAT(h) if h.custom_mode == 15 && h.base_mode.bits() == 1 | 8)
    );
    b.arm();
    assert_eq!(b.ap.v.mode.number(), 15);
    // Without CUSTOM_MODE_ENABLED, or a mode the vehicle lacks: DENIED.
    assert_eq!(
        b.command(MavCmd::MAV_CMD_DO_SET_MODE, [0., 4., 0., 0., 0., 0., 0.])
            .0,
        MavResult::MAV_RESULT_DENIED
    );
    assert_eq!(b.mode(7), MavResult::MAV_RESULT_DENIED);
    // HOLD is STANDBY; LOITER and RTL exist.
    assert_eq!(b.mode(4), MavResult::MAV_RESULT_ACCEPTED);
    let hb = on_link(&b.run_for(1.1), GCS_LINK)
        .into_iter()
        .find_map(|m| match m {
            MavMessage::HEARTBEAT(h) => Some(h),
            _ => None,
        })
        .unwrap();
    assert_eq!(
        (hb.system_status, hb.base_mode.bits()),
        (MavState::MAV_STATE_STANDBY, 1 | 128)
    );
    assert_eq!(b.mode(5), MavResult::MAV_RESULT_ACCEPTED);
    // Disarmed in RTL is fine; arming there is refused.
    b.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.; 7]);
    assert_eq!(b.mode(11), MavResult::MAV_RESULT_ACCEPTED);
    let (r, _) = b.command(
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1., 0., 0., 0., 0., 0., 0.],
    );
    assert_eq!(r, MavResult::MAV_RESULT_FAILED);
    // Unknown commands: UNSUPPORTED.
    assert_eq!(
        b.command(MavCmd::MAV_CMD_NAV_TAKEOFF, [0.; 7]).0,
        MavResult::MAV_RESULT_UNSUPPORTED
    );
}
