//! Without signing, the guidance obeys writes (commands, mission uploads and edits, parameter
//! sets) only from the ground stations in `guidance.trusted_gcs` (by default 255 and 245: QGC,
//! MAVProxy, DroneKit, MAVSDK); a stranger's writes are refused with the protocol's answer and
//! counted, and its reads are answered. With signing on, the key decides: signed writes are
//! obeyed from any system id, unsigned ones refused. Parameter requests broadcast to component
//! 0 are the autopilot's: the guidance does not answer them.

mod common;

use common::{frame, mission_count, mission_start, param_set};
use flowguide_config::Config;
use flowguide_core::mpc::NoClock;
use flowguide_guidance::{Guidance, Inline};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::text_of;
use flowguide_mavlink::MavMessage;

type G = Inline<flowguide_core::flow::Flow>;

fn send(g: &mut G, sys: u8, msg: MavMessage) -> Vec<MavMessage> {
    g.on_frame(&frame(sys, 190, msg), 0.0)
}

#[test]
fn a_strangers_writes_are_refused_and_counted_and_its_reads_answered() {
    let cfg = Config::default();
    assert_eq!(cfg.guidance.trusted_gcs, vec![255, 245]);
    let mut g = Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    );

    // Parameter write: the unchanged value comes back.
    let out = send(&mut g, 42, param_set("MPC_HORIZON", 7.0));
    let pv = out.iter().find_map(|m| match m {
        MavMessage::PARAM_VALUE(p) => Some((text_of(&p.param_id[..]), p.param_value)),
        _ => None,
    });
    assert_eq!(pv, Some(("MPC_HORIZON".to_string(), 4.0)));
    assert_eq!(g.config().mpc.horizon, 4.0);
    // Mission upload: denied, nothing requested.
    let out = send(&mut g, 42, mission_count(2));
    assert!(
        out.iter().any(|m| matches!(m, MavMessage::MISSION_ACK(a)
        if a.mavtype == MavMissionResult::MAV_MISSION_DENIED)),
        "{out:?}"
    );
    assert!(!out
        .iter()
        .any(|m| matches!(m, MavMessage::MISSION_REQUEST_INT(_))));
    // Command: denied.
    let out = send(&mut g, 42, mission_start());
    assert!(
        out.iter().any(|m| matches!(m, MavMessage::COMMAND_ACK(a)
        if a.result == MavResult::MAV_RESULT_DENIED)),
        "{out:?}"
    );
    assert_eq!(g.stats().untrusted_refused, 3);
    // Reads are answered.
    let out = send(
        &mut g,
        42,
        MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 191,
        }),
    );
    assert!(out.len() >= 10);
    assert_eq!(g.stats().untrusted_refused, 3);

    // The trusted GCS is obeyed.
    let out = send(&mut g, 255, param_set("MPC_HORIZON", 7.0));
    assert!(out
        .iter()
        .any(|m| matches!(m, MavMessage::PARAM_VALUE(p) if p.param_value == 7.0)));
    assert_eq!(g.config().mpc.horizon, 7.0);
    let out = send(&mut g, 255, mission_count(1));
    assert!(out
        .iter()
        .any(|m| matches!(m, MavMessage::MISSION_REQUEST_INT(_))));
}

#[test]
fn the_trusted_list_comes_from_the_config() {
    let mut cfg = Config::default();
    cfg.guidance.trusted_gcs = vec![42];
    let mut g = Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    );
    send(&mut g, 255, param_set("MPC_HORIZON", 7.0));
    assert_eq!(g.config().mpc.horizon, 4.0);
    send(&mut g, 42, param_set("MPC_HORIZON", 7.0));
    assert_eq!(g.config().mpc.horizon, 7.0);
    assert_eq!(g.stats().untrusted_refused, 1);
}

#[test]
fn with_signing_the_key_decides() {
    use flowguide_mavlink::codec::Auth;
    let mut cfg = Config::default();
    cfg.guidance.signing = Some(flowguide_guidance::SigningSettings {
        key_file: "unused-here.key".into(),
        link_id: 0,
        accept_unsigned_vehicle: false,
    });
    let mut g = Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    );
    let with = |auth: Auth, sys: u8, msg: MavMessage, g: &mut G| {
        let mut f = frame(sys, 190, msg);
        f.auth = auth;
        g.on_frame(&f, 0.0)
    };
    // Unsigned from the trusted station: refused, counted as unsigned.
    with(Auth::Unsigned, 255, param_set("MPC_HORIZON", 7.0), &mut g);
    assert_eq!(g.config().mpc.horizon, 4.0);
    assert_eq!(g.stats().unsigned_refused, 1);
    // Signed, from a system id in no list: obeyed, the key is what counts.
    with(Auth::Signed, 42, param_set("MPC_HORIZON", 7.0), &mut g);
    assert_eq!(g.config().mpc.horizon, 7.0);
    assert_eq!(g.stats().untrusted_refused, 0);
    with(Auth::Signed, 255, param_set("MPC_HORIZON", 6.0), &mut g);
    assert_eq!(g.config().mpc.horizon, 6.0);
    // Reads need no signature.
    let out = with(
        Auth::Unsigned,
        255,
        MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 191,
        }),
        &mut g,
    );
    assert!(out.iter().any(|m| matches!(m, MavMessage::PARAM_VALUE(_))));
    assert_eq!(g.stats().unsigned_refused, 1);
}

#[test]
fn mavsdk_is_obeyed_by_default_and_broadcast_parameter_requests_are_not_answered() {
    let cfg = Config::default();
    let mut g = Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    );
    send(&mut g, 245, param_set("MPC_HORIZON", 7.0));
    assert_eq!(g.config().mpc.horizon, 7.0);
    // DroneKit asks every component at once (target component 0): only the autopilot answers.
    for target_component in [0, 1] {
        let list = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component,
        });
        assert!(send(&mut g, 255, list).is_empty());
        let read = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: 0,
            target_system: 1,
            target_component,
            param_id: "".into(),
        });
        assert!(send(&mut g, 255, read).is_empty());
    }
    let mut broadcast_set = param_set("MPC_HORIZON", 5.0);
    if let MavMessage::PARAM_SET(s) = &mut broadcast_set {
        s.target_component = 0;
    }
    assert!(send(&mut g, 255, broadcast_set).is_empty());
    assert_eq!(g.config().mpc.horizon, 7.0);
    // Addressed to 191, they are.
    let out = send(
        &mut g,
        255,
        MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 191,
        }),
    );
    assert!(out.iter().any(|m| matches!(m, MavMessage::PARAM_VALUE(_))));
}

#[test]
fn with_signing_unsigned_reports_as_the_vehicle_are_refused_unless_it_cannot_sign() {
    use flowguide_mavlink::codec::Auth;
    use flowguide_mavlink::dialect::HEARTBEAT_DATA;
    for accept_unsigned_vehicle in [false, true] {
        let mut cfg = Config::default();
        cfg.guidance.signing = Some(flowguide_guidance::SigningSettings {
            key_file: "unused-here.key".into(),
            link_id: 0,
            accept_unsigned_vehicle,
        });
        let mut g = Inline::new(
            Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
            None,
            NoClock,
        );
        let mut f = frame(1, 1, MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
        f.auth = Auth::Unsigned;
        let out = g.on_frame(&f, 0.0);
        if accept_unsigned_vehicle {
            assert_eq!(g.stats().unsigned_vehicle_refused, 0);
        } else {
            assert!(out.is_empty(), "a refused report is never answered");
            assert_eq!(g.stats().unsigned_vehicle_refused, 1);
        }
        // Signed, it is the vehicle's.
        f.auth = Auth::Signed;
        g.on_frame(&f, 0.0);
        let refused = if accept_unsigned_vehicle { 0 } else { 1 };
        assert_eq!(g.stats().unsigned_vehicle_refused, refused);
    }
}
