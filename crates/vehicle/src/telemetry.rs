//! What each telemetry message holds, built from the vehicle's state, as ArduPilot Rover fills
//! them (`GCS_Common.cpp`, `Rover/GCS_Mavlink.cpp`). Frames: LOCAL_NED metres from the EKF
//! origin (model (0, 0)); lat / lon degrees x 1e7; altitudes mm (or m where the message says)
//! above mean sea level; velocities cm/s or m/s as each message says; heading from the
//! velocity over the ground.
//!
//! | id | message | content |
//! |---|---|---|
//! | 0 | HEARTBEAT | SURFACE_BOAT, ARDUPILOTMEGA, base_mode ([`crate::modes`]), custom_mode the Rover mode, system_status STANDBY in HOLD else ACTIVE |
//! | 1 | SYS_STATUS | GPS, AHRS, gyro, accelerometer, compass, battery, motor outputs and PREARM_CHECK present, enabled and healthy; GEOFENCE healthy (no fence, none breached); the battery ([`battery`]); errors_comm = frames dropped |
//! | 2 | SYSTEM_TIME | Unix time of boot + vehicle time; time_boot_ms |
//! | 24 | GPS_RAW_INT | 3-D fix, 12 satellites, HDOP 1.0, position (the fix's, [`crate::sensing`]), altitude, ground speed and course; between fixes NO_FIX, no satellites, no position |
//! | 30 | ATTITUDE | roll = pitch = 0; yaw = heading (rad, -pi..pi) |
//! | 32 | LOCAL_POSITION_NED | position (the fix's) and velocity over the ground from the EKF origin; not sent between fixes |
//! | 33 | GLOBAL_POSITION_INT | lat, lon (the fix's), alt AMSL (mm), relative_alt to home, velocity, heading; not sent between fixes |
//! | 42 | MISSION_CURRENT | seq, total (home excluded), mission_state, mission_mode (1 in AUTO), mission_id = the plan id |
//! | 49 | GPS_GLOBAL_ORIGIN | the EKF origin |
//! | 62 | NAV_CONTROLLER_OUTPUT | bearings, distance to the point, cross-track error (autopilot modes with a point) |
//! | 74 | VFR_HUD | ground speed (also as airspeed), heading, throttle (thrust / limit, %), alt AMSL |
//! | 85 | POSITION_TARGET_LOCAL_NED | the thrust in force, NED m/s (velocity mask) |
//! | 87 | POSITION_TARGET_GLOBAL_INT | the point steered to (frame GLOBAL, position mask 0xFFF8), when there is one; also to every link at once when a guided mode takes a new position target ([`position_target`]) |
//! | 147 | BATTERY_STATUS | the battery ([`battery`]) |
//! | 148 | AUTOPILOT_VERSION | [`CAPABILITIES`], version 4.5.0 (dev) |
//! | 193 | EKF_STATUS_REPORT | flags 0x33F (attitude, velocity, absolute and relative position, predicted), small variances |
//! | 242 | HOME_POSITION | home, and home from the EKF origin in NED m |
//! | 245 | EXTENDED_SYS_STATE | vtol and landed state UNDEFINED (as Rover) |
//! | 251 | NAMED_VALUE_FLOAT | ENERGY (`sum |u|^2 dt`, model units), FLOW_N / FLOW_E (the true current here, m/s), SP_LAG (s); with inexact fixes also TRUE_N / TRUE_E (the true position, LOCAL_NED m) and TRUE_VN / TRUE_VE (the true velocity over the ground, m/s), for scoring |

use flowguide_core::flow::FlowField;
use flowguide_core::frames::{deg_e7, Ned};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::out::named_value;
use flowguide_mavlink::setpoint::VELOCITY_ONLY;

use crate::modes::Mode;
use crate::state::VehicleState;

/// Protocol capabilities: MISSION_FLOAT, PARAM_FLOAT, MISSION_INT, COMMAND_INT,
/// SET_POSITION_TARGET_LOCAL_NED, SET_POSITION_TARGET_GLOBAL_INT, MAVLINK2 (8591). No FTP, no
/// fence or rally, no SET_ATTITUDE_TARGET.
pub const CAPABILITIES: u64 = 1 | 2 | 4 | 8 | 128 | 256 | 8192;

/// AUTOPILOT_VERSION.flight_sw_version: ArduPilot Rover 4.5.0, the release whose MAVLink
/// behaviour this vehicle follows, type DEV (0): major << 24 | minor << 16 | patch << 8 | type.
pub const FLIGHT_SW_VERSION: u32 = 4 << 24 | 5 << 16;

/// The banner (STATUSTEXT on PARAM_REQUEST_LIST and DO_SEND_BANNER), as ArduPilot's first line
/// names the firmware.
pub fn banner() -> [String; 2] {
    [
        format!(
            "ArduRover V4.5.0-dev (flowguide-sitl {})",
            env!("CARGO_PKG_VERSION")
        ),
        "flowguide SITL: a surface boat in the double gyre".into(),
    ]
}

/// EKF_STATUS_REPORT.flags of a healthy GPS-navigating vehicle.
pub const EKF_OK: u16 = 0x33F;

/// The virtual battery: a 12 V pack of [`BATTERY_WH`]; the thruster draws [`THRUST_POWER_W`]
/// at the thrust limit, in proportion to `|u|^2`, so the energy drawn is the actuation energy
/// of `flowguide simulate` (`sum |u|^2 dt`, model units) times `THRUST_POWER_W T_s / umax^2`.
pub const BATTERY_V: f64 = 12.0;
/// Capacity (Wh).
pub const BATTERY_WH: f64 = 100.0;
/// Draw at `|u| = umax` (W).
pub const THRUST_POWER_W: f64 = 10.0;

/// The battery now: (current A, energy drawn J, remaining %).
pub fn battery(v: &VehicleState) -> (f64, f64, f64) {
    let u = v.boat.thrust;
    let u2 = (u[0] * u[0] + u[1] * u[1]) / (v.umax * v.umax);
    let current_a = THRUST_POWER_W * u2 / BATTERY_V;
    let energy_j = THRUST_POWER_W * v.boat.frames.time_scale_s * v.boat.energy / (v.umax * v.umax);
    let remaining = (100.0 * (1.0 - energy_j / (BATTERY_WH * 3600.0))).clamp(0.0, 100.0);
    (current_a, energy_j, remaining)
}

/// What telemetry needs besides the vehicle's state.
#[derive(Debug, Clone, Copy)]
pub struct Extras {
    /// Unix time of boot (µs).
    pub start_unix_us: u64,
    /// Frames dropped so far.
    pub errors_comm: u64,
    /// Vehicle seconds from the report the last new setpoint was planned from to its arrival.
    pub sp_lag_s: f64,
    /// The vehicle's system id.
    pub sys: u8,
}

/// Heading (degrees, 0..360) of a velocity; 0 when still.
fn heading_deg(v: Ned) -> f64 {
    if v.north.hypot(v.east) < 1e-6 {
        return 0.0;
    }
    v.east.atan2(v.north).to_degrees().rem_euclid(360.0)
}

/// The telemetry message `id` now (several for NAMED_VALUE_FLOAT; none if `id` is not one the
/// vehicle sends, or has nothing to say now).
pub fn messages<F: FlowField + ?Sized>(
    id: u32,
    v: &VehicleState,
    flow: &F,
    x: &Extras,
) -> Vec<MavMessage> {
    let f = &v.boat.frames;
    let tau_us = v.boat.tau_us;
    let ms = (tau_us / 1000) as u32;
    let ned = v.boat.ned();
    let alt_mm = (v.alt_amsl_m * 1e3).round() as i32;
    let ground = || v.boat.ground_velocity(flow);
    let msg = match id {
        0 => heartbeat(v),
        1 => {
            use MavSysStatusSensor as S;
            let sensors = S::MAV_SYS_STATUS_SENSOR_3D_GYRO
                | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL
                | S::MAV_SYS_STATUS_SENSOR_3D_MAG
                | S::MAV_SYS_STATUS_SENSOR_GPS
                | S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
                | S::MAV_SYS_STATUS_AHRS
                | S::MAV_SYS_STATUS_SENSOR_BATTERY
                | S::MAV_SYS_STATUS_PREARM_CHECK;
            let (current_a, _, remaining) = battery(v);
            MavMessage::SYS_STATUS(SYS_STATUS_DATA {
                onboard_control_sensors_present: sensors,
                onboard_control_sensors_enabled: sensors,
                // No fence, so none breached: ArduPilot sets the GEOFENCE health bit whenever
                // its fence has not failed (MAVProxy says "fence breach" when it is clear).
                onboard_control_sensors_health: sensors | S::MAV_SYS_STATUS_GEOFENCE,
                voltage_battery: (BATTERY_V * 1e3) as u16,
                current_battery: (current_a * 100.0).round() as i16,
                battery_remaining: remaining.round() as i8,
                errors_comm: x.errors_comm.min(u16::MAX as u64) as u16,
                ..Default::default()
            })
        }
        2 => MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
            time_unix_usec: x.start_unix_us + tau_us,
            time_boot_ms: ms,
        }),
        24 => {
            let Some(fix) = v.gps.fix(ned) else {
                // Under water: no fix, no position (as a receiver without one reports).
                return vec![MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
                    time_usec: tau_us,
                    fix_type: GpsFixType::GPS_FIX_TYPE_NO_FIX,
                    eph: u16::MAX,
                    epv: u16::MAX,
                    vel: u16::MAX,
                    cog: u16::MAX,
                    satellites_visible: 0,
                    ..Default::default()
                })];
            };
            let (lat, lon) = f.ned_to_global(fix);
            let g = ground();
            let speed = g.north.hypot(g.east);
            MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
                time_usec: tau_us,
                fix_type: GpsFixType::GPS_FIX_TYPE_3D_FIX,
                lat: deg_e7(lat),
                lon: deg_e7(lon),
                alt: alt_mm,
                eph: 100,
                epv: 100,
                vel: (speed * 100.0).round() as u16,
                cog: (heading_deg(g) * 100.0).round() as u16 % 36000,
                satellites_visible: 12,
                alt_ellipsoid: alt_mm,
                h_acc: v.gps.h_acc_mm().unwrap_or(300),
                v_acc: 500,
                vel_acc: 100,
                hdg_acc: 0,
                yaw: 0,
            })
        }
        30 => {
            let h = heading_deg(ground()).to_radians();
            let yaw = if h > std::f64::consts::PI {
                h - 2.0 * std::f64::consts::PI
            } else {
                h
            };
            MavMessage::ATTITUDE(ATTITUDE_DATA {
                time_boot_ms: ms,
                yaw: yaw as f32,
                ..Default::default()
            })
        }
        32 => {
            let Some(fix) = v.gps.fix(ned) else {
                return Vec::new();
            };
            let g = ground();
            MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                time_boot_ms: ms,
                x: fix.north as f32,
                y: fix.east as f32,
                z: 0.0,
                vx: g.north as f32,
                vy: g.east as f32,
                vz: 0.0,
            })
        }
        33 => {
            let Some(fix) = v.gps.fix(ned) else {
                return Vec::new();
            };
            let (lat, lon) = f.ned_to_global(fix);
            let g = ground();
            let home_alt_mm = alt_mm; // the boat floats at home's altitude
            MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                time_boot_ms: ms,
                lat: deg_e7(lat),
                lon: deg_e7(lon),
                alt: alt_mm,
                relative_alt: alt_mm - home_alt_mm,
                vx: (g.north * 100.0).round() as i16,
                vy: (g.east * 100.0).round() as i16,
                vz: 0,
                hdg: (heading_deg(g) * 100.0).round() as u16 % 36000,
            })
        }
        42 => {
            let (seq, total, state, auto) = v.mission_progress();
            MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
                seq,
                total,
                mission_state: state,
                mission_mode: auto as u8,
                mission_id: v.mission.plan_id(),
                fence_id: 0,
                rally_points_id: 0,
            })
        }
        49 => MavMessage::GPS_GLOBAL_ORIGIN(GPS_GLOBAL_ORIGIN_DATA {
            latitude: deg_e7(f.origin_lat),
            longitude: deg_e7(f.origin_lon),
            altitude: alt_mm,
            time_usec: tau_us,
        }),
        62 => {
            let Some(n) = v.nav_status() else {
                return Vec::new();
            };
            MavMessage::NAV_CONTROLLER_OUTPUT(NAV_CONTROLLER_OUTPUT_DATA {
                nav_roll: 0.0,
                nav_pitch: 0.0,
                nav_bearing: n.nav_bearing_deg.round() as i16,
                target_bearing: n.target_bearing_deg.round() as i16,
                wp_dist: n.distance_m.round().min(u16::MAX as f64) as u16,
                alt_error: 0.0,
                aspd_error: 0.0,
                xtrack_error: n.crosstrack_m as f32,
            })
        }
        74 => {
            let g = ground();
            let speed = g.north.hypot(g.east) as f32;
            let u = v.boat.thrust;
            let throttle = 100.0 * u[0].hypot(u[1]) / v.umax;
            MavMessage::VFR_HUD(VFR_HUD_DATA {
                airspeed: speed,
                groundspeed: speed,
                heading: heading_deg(g).round() as i16 % 360,
                throttle: throttle.round().min(100.0) as u16,
                alt: v.alt_amsl_m as f32,
                climb: 0.0,
            })
        }
        85 => {
            let u = f.model_velocity_to_ned(v.thrust());
            MavMessage::POSITION_TARGET_LOCAL_NED(POSITION_TARGET_LOCAL_NED_DATA {
                time_boot_ms: ms,
                coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
                type_mask: PositionTargetTypemask::from_bits_truncate(VELOCITY_ONLY),
                vx: u.north as f32,
                vy: u.east as f32,
                ..Default::default()
            })
        }
        87 => {
            let Some(d) = v.destination() else {
                return Vec::new();
            };
            position_target(v, d)
        }
        147 => {
            let (current_a, energy_j, remaining) = battery(v);
            let mut voltages = [u16::MAX; 10];
            voltages[0] = (BATTERY_V * 1e3) as u16;
            MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
                current_consumed: (energy_j / BATTERY_V / 3.6).round() as i32,
                energy_consumed: (energy_j / 100.0).round() as i32,
                temperature: i16::MAX,
                voltages,
                current_battery: (current_a * 100.0).round() as i16,
                id: 0,
                battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
                mavtype: MavBatteryType::MAV_BATTERY_TYPE_LION,
                battery_remaining: remaining.round() as i8,
                time_remaining: 0,
                charge_state: MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_OK,
                ..Default::default()
            })
        }
        148 => autopilot_version(x.sys),
        193 => MavMessage::EKF_STATUS_REPORT(EKF_STATUS_REPORT_DATA {
            flags: EkfStatusFlags::from_bits_truncate(EKF_OK),
            velocity_variance: 0.02,
            pos_horiz_variance: 0.02,
            pos_vert_variance: 0.02,
            compass_variance: 0.02,
            terrain_alt_variance: 0.0,
            airspeed_variance: 0.0,
        }),
        242 => {
            let (hlat, hlon) = f.ned_to_global(v.home);
            MavMessage::HOME_POSITION(HOME_POSITION_DATA {
                latitude: deg_e7(hlat),
                longitude: deg_e7(hlon),
                altitude: alt_mm,
                x: v.home.north as f32,
                y: v.home.east as f32,
                z: 0.0,
                q: [1.0, 0.0, 0.0, 0.0],
                time_usec: tau_us,
                ..Default::default()
            })
        }
        245 => MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
            vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED,
            landed_state: MavLandedState::MAV_LANDED_STATE_UNDEFINED,
        }),
        251 => {
            let w = f.model_velocity_to_ned(v.boat.flow(flow));
            let mut out = vec![
                named_value(ms, "ENERGY", v.boat.energy),
                named_value(ms, "FLOW_N", w.north),
                named_value(ms, "FLOW_E", w.east),
                named_value(ms, "SP_LAG", x.sp_lag_s),
            ];
            if !v.gps.exact() {
                // The simulator's truth, which the position reports no longer carry.
                let g = ground();
                out.extend([
                    named_value(ms, "TRUE_N", ned.north),
                    named_value(ms, "TRUE_E", ned.east),
                    named_value(ms, "TRUE_VN", g.north),
                    named_value(ms, "TRUE_VE", g.east),
                ]);
            }
            return out;
        }
        _ => return Vec::new(),
    };
    vec![msg]
}

/// POSITION_TARGET_GLOBAL_INT of the point `d` (LOCAL_NED m) steered to: frame GLOBAL,
/// position mask 0xFFF8.
pub fn position_target(v: &VehicleState, d: Ned) -> MavMessage {
    let (lat, lon) = v.boat.frames.ned_to_global(d);
    MavMessage::POSITION_TARGET_GLOBAL_INT(POSITION_TARGET_GLOBAL_INT_DATA {
        time_boot_ms: (v.boat.tau_us / 1000) as u32,
        coordinate_frame: MavFrame::MAV_FRAME_GLOBAL,
        type_mask: PositionTargetTypemask::from_bits_retain(0xFFF8),
        lat_int: deg_e7(lat),
        lon_int: deg_e7(lon),
        alt: v.alt_amsl_m as f32,
        ..Default::default()
    })
}

/// The HEARTBEAT.
pub fn heartbeat(v: &VehicleState) -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: v.mode.number(),
        mavtype: MavType::MAV_TYPE_SURFACE_BOAT,
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        base_mode: v.mode.base_mode(v.armed),
        system_status: if v.mode == Mode::Hold {
            MavState::MAV_STATE_STANDBY
        } else {
            MavState::MAV_STATE_ACTIVE
        },
        mavlink_version: 3,
    })
}

/// AUTOPILOT_VERSION of the vehicle with system id `sys`.
pub fn autopilot_version(sys: u8) -> MavMessage {
    MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
        capabilities: MavProtocolCapability::from_bits_truncate(CAPABILITIES),
        flight_sw_version: FLIGHT_SW_VERSION,
        middleware_sw_version: 0,
        os_sw_version: 0,
        board_version: 0,
        flight_custom_version: *b"flowguid",
        middleware_custom_version: [0; 8],
        os_custom_version: [0; 8],
        vendor_id: 0,
        product_id: 0,
        uid: sys as u64,
        uid2: [0; 18],
    })
}

/// Whether [`messages`] knows `id` (it may still have nothing to say now).
pub fn knows(id: u32) -> bool {
    matches!(
        id,
        0 | 1
            | 2
            | 24
            | 30
            | 32
            | 33
            | 42
            | 49
            | 62
            | 74
            | 85
            | 87
            | 147
            | 148
            | 193
            | 242
            | 245
            | 251
    )
}
