//! The vehicle as an autopilot sees it, without its MAVLink: the boat, its mode and arming, the
//! stored mission and AUTO's progress through it, GUIDED's target, the parameters, home. Pure:
//! time advances only by [`VehicleState::step`].
//!
//! Each physics step the mode decides how to steer ([`Steer`]): MANUAL and HOLD not at all,
//! LOITER at the point where it was entered, RTL home then station there, GUIDED by its
//! target ([`crate::guided`]), AUTO by the mission ([`crate::auto`]). The steering gives a
//! velocity through the water (LOCAL_NED m/s, [`crate::nav`]) at the speed in force (WP_SPEED
//! on entering a mode, DO_CHANGE_SPEED after); it becomes the thrust in the model frame,
//! clamped per axis to `umax` (the MPC's box), and zero while disarmed. The boat then drifts in
//! the current plus that thrust ([`crate::physics`]).

use flowguide_core::flow::{Domain, FlowField, Vec2};
use flowguide_core::frames::Ned;
use flowguide_mavlink::dialect::MissionState;
use flowguide_mission::{Geo, MissionItem, Options, Server};

use crate::auto::{Auto, AutoSteer, Run, World};
use crate::config::VehicleConfig;
use crate::event::Event;
use crate::guided::Guided;
use crate::modes::Mode;
use crate::nav::{bearing_deg, crosstrack, distance, Steer};
use crate::params::Params;
use crate::physics::Boat;
use crate::sensing::Gps;

/// What happened to an offered velocity setpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetpointOutcome {
    Applied,
    /// Velocity not finite.
    NotFinite,
    /// Not armed in a guided mode.
    NotGuided,
}

/// Counters of what the vehicle did with its setpoints.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct SetpointCounts {
    pub applied: u64,
    pub not_finite: u64,
    pub ignored: u64,
    pub timeouts: u64,
}

/// NAV_CONTROLLER_OUTPUT's content: where the autopilot steers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavStatus {
    /// Bearing of the velocity commanded (degrees).
    pub nav_bearing_deg: f64,
    /// Bearing to the point (degrees).
    pub target_bearing_deg: f64,
    pub distance_m: f64,
    pub crosstrack_m: f64,
}

/// The vehicle's state.
#[derive(Debug, Clone)]
pub struct VehicleState {
    pub boat: Boat,
    pub mode: Mode,
    pub armed: bool,
    pub params: Params,
    /// The stored mission and its protocol.
    pub mission: Server,
    pub auto: Auto,
    pub guided: Guided,
    /// RTL's way home (a position target).
    rtl: Guided,
    /// LOITER's point.
    loiter_at: Ned,
    /// Home, LOCAL_NED m.
    pub home: Ned,
    /// Altitude the vehicle reports (m above mean sea level).
    pub alt_amsl_m: f64,
    /// The speed in force (m/s).
    pub speed_ms: f64,
    /// Thrust bound per axis (model units).
    pub umax: f64,
    /// The flow's domain (where mission points must lie).
    pub domain: Domain,
    /// The steering of the last step.
    pub steer: Steer,
    pub setpoints: SetpointCounts,
    /// The position fixes its reports carry.
    pub gps: Gps,
    events: Vec<Event>,
}

impl VehicleState {
    /// A disarmed vehicle in MANUAL at boot, holding `items` (home excluded).
    pub fn new(cfg: &VehicleConfig, domain: Domain, items: Vec<MissionItem>) -> Self {
        let s = &cfg.vehicle;
        let speed_limit_ms = cfg.umax * cfg.frames.speed_scale();
        let params = Params {
            wp_speed_ms: s.wp_speed_ms.unwrap_or(speed_limit_ms).min(speed_limit_ms),
            wp_radius_m: s.wp_radius_m,
            loit_radius_m: s.loit_radius_m,
            mission_done: s.mission_done,
            guid_timeout_s: s.setpoint_timeout_s,
            speedup: s.speedup,
            speed_limit_ms,
        };
        let boat = Boat::new(cfg.frames.clone(), cfg.start);
        let home = boat.ned();
        Self {
            mode: Mode::Manual,
            armed: false,
            speed_ms: params.wp_speed_ms,
            params,
            mission: Server::new(Options::ardupilot(), items),
            auto: Auto::default(),
            guided: Guided::default(),
            rtl: Guided::default(),
            loiter_at: home,
            home,
            alt_amsl_m: cfg.frames.origin_alt_m + s.antenna_height_m,
            umax: cfg.umax,
            domain,
            steer: Steer::Idle,
            setpoints: SetpointCounts::default(),
            gps: Gps::new(&s.sensing),
            events: Vec::new(),
            boat,
        }
    }

    /// Where mission points are checked.
    pub fn geo(&self) -> Geo<'_> {
        Geo {
            frames: &self.boat.frames,
            domain: self.domain,
        }
    }

    /// What happened since the last call.
    pub fn take_events(&mut self) -> Vec<Event> {
        std::mem::take(&mut self.events)
    }

    /// GUIDED, or AUTO inside a NAV_GUIDED_ENABLE item: where a companion's targets count.
    pub fn in_guided_mode(&self) -> bool {
        self.mode == Mode::Guided || (self.mode == Mode::Auto && self.auto.in_guided())
    }

    /// Changes mode; `Err(why)` if the mode refuses (AUTO without a mission).
    pub fn set_mode(&mut self, mode: Mode) -> Result<(), String> {
        if mode == self.mode {
            return Ok(());
        }
        let n = self.mission.items().len();
        if mode == Mode::Auto && n == 0 {
            return Err("No Mission. Can't set AUTO.".into());
        }
        if self.mode == Mode::Auto {
            self.auto.stop();
            self.events.push(Event::Current);
        }
        let pos = self.boat.ned();
        self.speed_ms = self.params.wp_speed_ms;
        match mode {
            Mode::Guided => self.guided = Guided::default(),
            Mode::Auto => self.auto.start_or_resume(n, &mut self.events),
            Mode::Loiter => self.loiter_at = pos,
            Mode::Rtl => self.rtl.set_position(pos, self.home),
            Mode::Manual | Mode::Hold => {}
        }
        self.mode = mode;
        self.events
            .push(Event::info(format!("mode {}", mode.name())));
        Ok(())
    }

    /// Arms or disarms; `Err(why)` if arming is refused (in RTL, as ArduPilot).
    pub fn set_armed(&mut self, armed: bool) -> Result<(), String> {
        if armed && !self.armed && self.mode == Mode::Rtl {
            return Err("Arm: Mode not armable".into());
        }
        if !armed {
            self.guided = Guided::default();
        }
        if armed != self.armed {
            self.events
                .push(Event::info(if armed { "armed" } else { "disarmed" }));
        }
        self.armed = armed;
        Ok(())
    }

    /// A velocity setpoint (NED m/s through the water), clamped per axis to the thrust limit.
    pub fn offer_velocity(&mut self, v: Ned) -> SetpointOutcome {
        let outcome = if !(v.north.is_finite() && v.east.is_finite()) {
            SetpointOutcome::NotFinite
        } else if !(self.armed && self.in_guided_mode()) {
            SetpointOutcome::NotGuided
        } else {
            let u = self.clamp(self.boat.frames.ned_velocity_to_model(v));
            let v = self.boat.frames.model_velocity_to_ned(u);
            self.guided.set_velocity(v, self.boat.tau_us);
            SetpointOutcome::Applied
        };
        match outcome {
            SetpointOutcome::Applied => self.setpoints.applied += 1,
            SetpointOutcome::NotFinite => self.setpoints.not_finite += 1,
            SetpointOutcome::NotGuided => self.setpoints.ignored += 1,
        }
        outcome
    }

    /// A position target (LOCAL_NED m); `false` (ignored) outside a guided mode.
    pub fn set_target(&mut self, dest: Ned) -> bool {
        if !(self.in_guided_mode() && dest.north.is_finite() && dest.east.is_finite()) {
            return false;
        }
        self.guided.set_position(self.boat.ned(), dest);
        self.events.push(Event::Target(dest));
        true
    }

    /// Moves home to `home` (LOCAL_NED m).
    pub fn set_home(&mut self, home: Ned) {
        self.home = home;
        self.events.push(Event::Home);
    }

    /// DO_CHANGE_SPEED: `false` where no speed is steered by (MANUAL, HOLD) or `v` is not > 0.
    pub fn change_speed(&mut self, v: f64) -> bool {
        if !(self.mode.is_autopilot() && v.is_finite() && v > 0.0) {
            return false;
        }
        self.speed_ms = v.min(self.params.speed_limit_ms);
        true
    }

    fn clamp(&self, u: Vec2) -> Vec2 {
        let c = |a: f64| a.clamp(-self.umax, self.umax);
        [c(u[0]), c(u[1])]
    }

    /// The thrust being applied (model units).
    pub fn thrust(&self) -> Vec2 {
        self.boat.thrust
    }

    /// Advances one physics step of `h_us`.
    pub fn step<F: FlowField + ?Sized>(&mut self, flow: &F, h_us: u64) {
        let pos = self.boat.ned();
        let tau = self.boat.tau_us;
        let timeout_us = (self.params.guid_timeout_s * 1e6).round() as u64;
        let radius = self.params.wp_radius_m;
        let before = self.events.len();
        let ev = &mut self.events;
        let steer = match self.mode {
            Mode::Manual | Mode::Hold => Steer::Idle,
            Mode::Loiter => Steer::Loiter(self.loiter_at),
            Mode::Rtl => self.rtl.steer(pos, tau, timeout_us, radius, ev),
            Mode::Guided => self.guided.steer(pos, tau, timeout_us, radius, ev),
            Mode::Auto => {
                let world = World {
                    pos,
                    tau_us: tau,
                    items: self.mission.items(),
                    frames: &self.boat.frames,
                    home: self.home,
                    params: &self.params,
                    armed: self.armed,
                };
                match self
                    .auto
                    .steer(&world, &mut self.speed_ms, &mut self.guided, ev)
                {
                    AutoSteer::Own(s) => s,
                    AutoSteer::Guided => self.guided.steer(pos, tau, timeout_us, radius, ev),
                }
            }
        };
        if self.events[before..].contains(&Event::SetpointTimeout) {
            self.setpoints.timeouts += 1;
        }
        let v = steer.velocity(pos, self.speed_ms, self.params.loit_radius_m);
        let u = if self.armed {
            self.clamp(self.boat.frames.ned_velocity_to_model(v))
        } else {
            [0.0, 0.0]
        };
        self.steer = steer;
        self.boat.step(flow, u, h_us);
    }

    /// The point the autopilot steers to, if any (POSITION_TARGET_GLOBAL_INT).
    pub fn destination(&self) -> Option<Ned> {
        match self.mode {
            Mode::Manual | Mode::Hold => None,
            Mode::Loiter => Some(self.loiter_at),
            Mode::Rtl => self.rtl.destination(),
            Mode::Guided => self.guided.destination(),
            Mode::Auto if self.auto.in_guided() => {
                self.guided.destination().or(self.auto.destination())
            }
            Mode::Auto => self.auto.destination(),
        }
    }

    /// Where the autopilot steers (autopilot modes with a point only).
    pub fn nav_status(&self) -> Option<NavStatus> {
        if !self.mode.is_autopilot() {
            return None;
        }
        let pos = self.boat.ned();
        let dest = self.destination()?;
        let u = self.boat.frames.model_velocity_to_ned(self.boat.thrust);
        let nav = if u.north == 0.0 && u.east == 0.0 {
            bearing_deg(pos, dest)
        } else {
            bearing_deg(
                Ned {
                    north: 0.0,
                    east: 0.0,
                },
                u,
            )
        };
        let leg = match self.mode {
            Mode::Auto => self.auto.leg(),
            _ => None,
        };
        Some(NavStatus {
            nav_bearing_deg: nav,
            target_bearing_deg: bearing_deg(pos, dest),
            distance_m: distance(pos, dest),
            crosstrack_m: leg.map_or(0.0, |l| crosstrack(pos, l)),
        })
    }

    /// MISSION_CURRENT's seq, total (home excluded) and MISSION_STATE, and whether the mode
    /// flies the mission.
    pub fn mission_progress(&self) -> (u16, u16, MissionState, bool) {
        let n = self.mission.items().len() as u16;
        let state = if n == 0 {
            MissionState::MISSION_STATE_NO_MISSION
        } else {
            match self.auto.run {
                Run::Stopped => MissionState::MISSION_STATE_NOT_STARTED,
                Run::Running => MissionState::MISSION_STATE_ACTIVE,
                Run::Complete => MissionState::MISSION_STATE_COMPLETE,
            }
        };
        (self.auto.current, n, state, self.mode == Mode::Auto)
    }
}
