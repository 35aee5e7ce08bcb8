//! AUTO: the vehicle flies its stored mission itself, as ArduPilot Rover's `mode_auto.cpp` and
//! `AP_Mission` do, ignoring the current. Positions in LOCAL_NED metres, times in vehicle µs.
//!
//! Items are numbered as on the wire: 0 is home, the mission is 1..=n. Entering AUTO starts
//! the mission at item 1, or resumes it at the current item (a finished mission starts again);
//! leaving AUTO stops it where it is. Per item:
//!
//! | item | what the boat does | done (MISSION_ITEM_REACHED) |
//! |---|---|---|
//! | NAV_WAYPOINT | straight for the point at the speed in force | on arrival (WP_RADIUS or the finish line; the item's param2 is ignored, as Rover does), after `hold_s` of station-keeping if given |
//! | NAV_LOITER_TIME | to the point, then station where it arrived | `hold_s` after arrival ("Finished active loiter") |
//! | NAV_LOITER_UNLIM | to the point, then station where it arrived | never |
//! | NAV_RETURN_TO_LAUNCH | to home | on arrival |
//! | NAV_GUIDED_ENABLE on | the GUIDED target steers ([`crate::guided`]): a companion's setpoints | within WP_RADIUS of the item's point (never without one) |
//! | NAV_GUIDED_ENABLE off, DO_CHANGE_SPEED | (DO_CHANGE_SPEED: the speed for the legs after it, cut to the thrust limit) | at once |
//!
//! A leg starts at the previous leg's point, or where the boat is when the item starts. After
//! the last item: "Mission Complete", the state COMPLETE, and MIS_DONE_BEHAVE: hold (no thrust)
//! or loiter where it finished. Disarmed, nothing moves on. A new plan arriving in AUTO
//! restarts the current item ("Auto mission changed, restarted command"); out of AUTO it
//! resets the mission to its start.

use flowguide_core::frames::{ModelFrame, Ned};
use flowguide_mission::{Cmd, MissionItem};

use crate::config::MissionDone;
use crate::event::Event;
use crate::guided::Guided;
use crate::nav::{distance, reached, Leg, Steer};
use crate::params::Params;

/// Where the mission stands (AP_Mission's states).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Run {
    Stopped,
    Running,
    Complete,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// The current item has not begun.
    Start,
    Driving(Leg),
    /// Keeping station at `at` until `until_us` (forever if `None`).
    Holding {
        at: Ned,
        until_us: Option<u64>,
    },
    /// A companion steers until the boat is within WP_RADIUS of `dest`.
    Guided {
        dest: Option<Ned>,
    },
}

/// What steers in AUTO now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AutoSteer {
    Own(Steer),
    /// The GUIDED target (inside NAV_GUIDED_ENABLE).
    Guided,
}

/// The world AUTO looks at in one step.
#[derive(Debug, Clone, Copy)]
pub struct World<'a> {
    pub pos: Ned,
    pub tau_us: u64,
    /// Items 1..=n.
    pub items: &'a [MissionItem],
    pub frames: &'a ModelFrame,
    pub home: Ned,
    pub params: &'a Params,
    pub armed: bool,
}

/// AUTO's state.
#[derive(Debug, Clone, PartialEq)]
pub struct Auto {
    /// The current item (0 before the mission has begun).
    pub current: u16,
    pub run: Run,
    phase: Phase,
    /// Where the next leg starts; `None`: where the boat is.
    leg_origin: Option<Ned>,
    /// Where the boat keeps station after the last item (MIS_DONE_BEHAVE loiter).
    done_at: Option<Ned>,
}

impl Default for Auto {
    fn default() -> Self {
        Self {
            current: 0,
            run: Run::Stopped,
            phase: Phase::Start,
            leg_origin: None,
            done_at: None,
        }
    }
}

fn short_name(cmd: Cmd) -> &'static str {
    match cmd {
        Cmd::Waypoint { .. } => "WP",
        Cmd::LoiterUnlim => "LoitUnlim",
        Cmd::LoiterTime { .. } => "LoitTime",
        Cmd::ReturnToLaunch => "RTL",
        Cmd::GuidedEnable { .. } => "GuidedEnable",
        Cmd::ChangeSpeed { .. } => "ChangeSpeed",
    }
}

impl Auto {
    /// Entering AUTO with `n` items: starts or resumes the mission.
    pub fn start_or_resume(&mut self, n: usize, events: &mut Vec<Event>) {
        if self.run == Run::Complete || self.current == 0 || self.current as usize > n {
            self.current = 1;
        }
        self.run = Run::Running;
        self.phase = Phase::Start;
        self.leg_origin = None;
        self.done_at = None;
        events.push(Event::Current);
    }

    /// Leaving AUTO.
    pub fn stop(&mut self) {
        if self.run == Run::Running {
            self.run = Run::Stopped;
        }
        self.phase = Phase::Start;
    }

    /// MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT: `false` if `seq` is not an item of the `n`.
    /// 0 means 1 (restart). Running, the mission jumps there now; otherwise it will resume there.
    pub fn set_current(&mut self, seq: u16, n: usize) -> bool {
        let seq = seq.max(1);
        if n == 0 || seq as usize > n {
            return false;
        }
        self.current = seq;
        self.phase = Phase::Start;
        self.leg_origin = None;
        if self.run == Run::Complete {
            self.run = Run::Stopped;
        }
        true
    }

    /// A new plan of `n` items was stored.
    pub fn plan_changed(&mut self, n: usize, events: &mut Vec<Event>) {
        if self.run == Run::Running {
            self.current = self.current.clamp(1, n.max(1) as u16);
            self.phase = Phase::Start;
            self.leg_origin = None;
            events.push(Event::info("Auto mission changed, restarted command"));
        } else {
            *self = Auto::default();
        }
        events.push(Event::Current);
    }

    /// Whether a NAV_GUIDED_ENABLE item hands the steering to GUIDED's target now.
    pub fn in_guided(&self) -> bool {
        self.run == Run::Running && matches!(self.phase, Phase::Guided { .. })
    }

    /// The point steered to now, if any.
    pub fn destination(&self) -> Option<Ned> {
        match self.phase {
            Phase::Driving(leg) => Some(leg.dest),
            Phase::Holding { at, .. } => Some(at),
            Phase::Guided { dest } => dest,
            Phase::Start => self.done_at,
        }
    }

    /// The leg being driven, if any.
    pub fn leg(&self) -> Option<Leg> {
        match self.phase {
            Phase::Driving(leg) => Some(leg),
            _ => None,
        }
    }

    fn advance(&mut self, n: usize, w: &World, events: &mut Vec<Event>) {
        if (self.current as usize) < n {
            self.current += 1;
            self.phase = Phase::Start;
        } else {
            self.run = Run::Complete;
            self.phase = Phase::Start;
            self.done_at = (w.params.mission_done == MissionDone::Loiter).then_some(w.pos);
            events.push(Event::info("Mission Complete"));
        }
        events.push(Event::Current);
    }

    fn reached(&mut self, n: usize, w: &World, events: &mut Vec<Event>) {
        events.push(Event::Reached(self.current));
        self.advance(n, w, events);
    }

    /// One step: what steers now. `speed_ms` is the speed in force (DO_CHANGE_SPEED sets it);
    /// `guided` is reset when a NAV_GUIDED_ENABLE item begins.
    pub fn steer(
        &mut self,
        w: &World,
        speed_ms: &mut f64,
        guided: &mut Guided,
        events: &mut Vec<Event>,
    ) -> AutoSteer {
        let n = w.items.len();
        // Each pass returns, begins the current item or finishes it: at most two a item.
        for _ in 0..=2 * n + 1 {
            match self.run {
                Run::Running if w.armed => {}
                Run::Complete => {
                    return AutoSteer::Own(self.done_at.map_or(Steer::Idle, Steer::Loiter))
                }
                _ => return AutoSteer::Own(Steer::Idle),
            }
            let Some(item) = (self.current as usize)
                .checked_sub(1)
                .and_then(|i| w.items.get(i))
            else {
                self.run = Run::Complete;
                events.push(Event::Current);
                return AutoSteer::Own(Steer::Idle);
            };
            let seq = self.current;
            let point = item.target.map(|t| w.frames.model_to_ned(t));
            let radius = w.params.wp_radius_m;
            match self.phase {
                Phase::Start => {
                    events.push(Event::info(format!(
                        "Mission: {seq} {}",
                        short_name(item.cmd)
                    )));
                    match item.cmd {
                        Cmd::ChangeSpeed { speed_ms: s } => {
                            if let Some(s) = s {
                                *speed_ms = s.min(w.params.speed_limit_ms);
                                events.push(Event::info(format!("speed: {:.3} m/s", *speed_ms)));
                            }
                            self.reached(n, w, events);
                        }
                        Cmd::GuidedEnable { on: false } => self.reached(n, w, events),
                        Cmd::GuidedEnable { on: true } => {
                            *guided = Guided::default();
                            self.phase = Phase::Guided { dest: point };
                        }
                        _ => {
                            let dest = match item.cmd {
                                Cmd::ReturnToLaunch => w.home,
                                _ => point.expect("nav items with a point are checked"),
                            };
                            let origin = self.leg_origin.unwrap_or(w.pos);
                            self.phase = Phase::Driving(Leg { origin, dest });
                        }
                    }
                }
                Phase::Driving(leg) => {
                    if !reached(w.pos, leg, radius) {
                        return AutoSteer::Own(Steer::Goto(leg));
                    }
                    self.leg_origin = Some(leg.dest);
                    let hold = |s: f64| Some(w.tau_us + (s * 1e6).round() as u64);
                    match item.cmd {
                        Cmd::Waypoint { hold_s, .. } if hold_s > 0.0 => {
                            events.push(Event::info(format!(
                                "Reached waypoint #{seq}. Loiter for {hold_s:.0} seconds"
                            )));
                            self.phase = Phase::Holding {
                                at: w.pos,
                                until_us: hold(hold_s),
                            };
                        }
                        Cmd::LoiterTime { hold_s } => {
                            events.push(Event::info(format!("Reached waypoint #{seq}")));
                            self.phase = Phase::Holding {
                                at: w.pos,
                                until_us: hold(hold_s),
                            };
                        }
                        Cmd::LoiterUnlim => {
                            events.push(Event::info(format!("Reached waypoint #{seq}")));
                            self.phase = Phase::Holding {
                                at: w.pos,
                                until_us: None,
                            };
                        }
                        _ => {
                            events.push(Event::info(format!("Reached waypoint #{seq}")));
                            self.reached(n, w, events);
                        }
                    }
                }
                Phase::Holding { at, until_us } => match until_us {
                    Some(t) if w.tau_us >= t => {
                        if matches!(item.cmd, Cmd::LoiterTime { .. }) {
                            events.push(Event::info("Finished active loiter"));
                        }
                        self.reached(n, w, events);
                    }
                    _ => return AutoSteer::Own(Steer::Loiter(at)),
                },
                Phase::Guided { dest } => {
                    if dest.is_some_and(|d| distance(w.pos, d) <= radius) {
                        self.reached(n, w, events);
                    } else {
                        return AutoSteer::Guided;
                    }
                }
            }
        }
        AutoSteer::Own(Steer::Idle)
    }
}
