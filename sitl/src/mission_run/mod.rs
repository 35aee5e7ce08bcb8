//! One command, one whole SITL mission: the bundled vehicle, the guidance and a ground-station
//! role in one process, talking MAVLink over local UDP exactly as separate processes would.
//!
//! 1. The vehicle starts with its GCS links (the user's, default `udpout:127.0.0.1:14550`, so
//!    QGroundControl / MAVProxy / pymavlink can watch, plus the runner's own) and a companion
//!    link; the guidance connects to the companion link with a fresh state directory.
//! 2. The runner (system 255, component 190) waits for the heartbeats and flies the mission
//!    as a ground station does: it uploads it to the vehicle (component 1, home at item 0,
//!    the mission protocol with resends), sets its [`Pilot`]'s mode and arms. In GUIDED the
//!    guidance mirrors the vehicle's mission and flies it (the run's clock starts at its first
//!    plan); in AUTO (the baseline, no guidance started) the vehicle flies it by itself. Then
//!    it watches for `duration` model time units of vehicle time.
//! 3. It stops both, reads the vehicle's `.tlog` and scores the run exactly as
//!    `flowguide simulate` scores its own (see [`score()`]), with each item's arrival; [`run`]
//!    runs `flowguide simulate` from the same start state and model time for the reference,
//!    and writes `summary.json`, `track.png`, `vehicle.tlog` and `guidance.tlog`.
//!
//! | module | its job |
//! |---|---|
//! | [`file`](mod@file) | the mission file: schema, checks, the mission as uploaded |
//! | [`gcs`] | the ground-station role: its commands and mission messages, its UDP client |
//! | [`score`](mod@score) | the run scored from the vehicle's `.tlog`, each item's arrival |
//! | this module | the run: vehicle and guidance started, the mission flown, the outputs written |

pub mod file;
pub mod gcs;
pub mod score;

pub use file::{ItemSpec, MissionFile};
pub use gcs::{Command, MissionProgress, GCS_COMP, GCS_SYS};
pub use score::{score, Arrival, Score};

use std::path::{Path, PathBuf};

use flowguide_config::{Config, LoadedFlow};
use flowguide_core::flow::{Flow, Perturbed, Vec2};
use flowguide_core::mpc::{NoClock, TerminalKind, ValueKey};
use flowguide_core::sim::Summary;
use flowguide_guidance::ids::MODE_GUIDED;
use flowguide_guidance::run::value_table;
use flowguide_guidance::store::Store;
use flowguide_guidance::{GuidanceStats, Signing, SigningSettings};
use flowguide_mavlink::codec::Frame;
use flowguide_mavlink::tlog::{self, TlogWriter};
use flowguide_mavlink::udp::{Endpoint, UdpLink};
use flowguide_plot::draw::trajectory_png;
use flowguide_vehicle::faults::FaultSettings;
use flowguide_vehicle::modes::Mode;
use flowguide_vehicle::signing::SigningOptions;
use flowguide_vehicle::{Links, RunOptions, VehicleReport};
use serde::Serialize;
use tokio::sync::watch;

use gcs::{fly, Gcs};

/// How the runner is set up.
#[derive(Debug, Clone)]
pub struct RunnerOptions {
    /// Extra GCS links of the vehicle (default `udpout:127.0.0.1:14550`).
    pub gcs: Vec<Endpoint>,
    /// Output directory (tlogs, summary, PNG, the guidance's state).
    pub out_dir: PathBuf,
    /// Show a progress bar.
    pub progress: bool,
    /// Faults on the link between the vehicle and the guidance.
    pub faults: FaultSettings,
    /// The vehicle's signing ([`crate::args::vehicle_signing`]); with a key, the guidance and
    /// the runner's ground station sign on it too.
    pub signing: SigningOptions,
}

/// Who flies the mission: the autopilot alone (the baseline a user has without flowguide) or
/// the guidance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Pilot {
    /// The mission uploaded to the vehicle (component 1, home at item 0) as a ground station
    /// uploads it, the vehicle armed in AUTO: its own navigation, straight at each point at
    /// WP_SPEED, ignoring the current. No guidance runs.
    Auto,
    /// The same upload to the vehicle (component 1), the vehicle armed in GUIDED: the guidance
    /// mirrors the vehicle's mission (downloads it from component 1), flies it with velocity
    /// setpoints and keeps the vehicle's current item in step, as it does for any ground
    /// station's mission.
    Guidance,
}

impl Pilot {
    /// The name in tables and file names.
    pub fn name(self) -> &'static str {
        match self {
            Pilot::Auto => "auto",
            Pilot::Guidance => "guidance",
        }
    }

    /// The vehicle's mode while it flies.
    pub fn mode(self) -> u32 {
        match self {
            Pilot::Auto => Mode::Auto.number(),
            Pilot::Guidance => MODE_GUIDED,
        }
    }
}

/// Why a mission run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
    #[error("mission run: {0}")]
    Protocol(String),
    #[error("{0}")]
    Other(String),
}

pub(crate) fn io(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> RunError {
    let context = context.into();
    move |source| RunError::Io { context, source }
}

/// Everything a mission run reports (`summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct MissionSummary {
    pub mission: Score,
    /// `flowguide simulate` from the same start state and model time (when every item has the
    /// same point, so that the two runs steer to the same goal).
    pub reference: Option<Summary>,
    /// `mission.j_total / reference.j_total`.
    pub j_total_ratio: Option<f64>,
    pub guidance: GuidanceStats,
    pub vehicle: VehicleReport,
    /// (the vehicle's item seq, home being 0; vehicle time s) of each MISSION_ITEM_REACHED
    /// heard, from the vehicle in AUTO or the guidance in GUIDED (one datagram each: a lossy
    /// link can lose one).
    pub reached: Vec<(u16, f64)>,
    /// The mission's progress as a ground station reads it: the last MISSION_CURRENT heard
    /// (sent once a second and on every change, so a lost one is made good by the next).
    pub mission_current: Option<MissionProgress>,
    pub statustext: Vec<String>,
}

/// A flown mission, before it is scored: what the runner's ground station heard, the run
/// reports, and the vehicle's `.tlog` read back.
#[derive(Debug, Clone)]
pub struct Flight {
    /// The vehicle's `.tlog` (every frame it sent and received, in order).
    pub frames: Vec<(u64, Frame)>,
    pub vehicle: VehicleReport,
    /// The guidance's counters (none in AUTO: no guidance runs).
    pub guidance: Option<GuidanceStats>,
    /// (the vehicle's item seq, home being 0; vehicle time s) of each MISSION_ITEM_REACHED
    /// heard, from the vehicle or the guidance.
    pub reached: Vec<(u16, f64)>,
    /// The last MISSION_CURRENT of the vehicle heard.
    pub mission_current: Option<MissionProgress>,
    pub statustext: Vec<String>,
}

/// Builds the value tables of the mission's goals into the guidance's state directory before
/// the flight, where the guidance reads them when it first plans towards each goal: built
/// during the flight, the MPC would plan its first steps without them (measured on the README
/// mission at T_H 2: the table came 10 model units late, and the mission cost 1.26x the
/// offline run's).
async fn prepare_value_tables(
    cfg: &Config,
    flow: &Flow,
    mission: &MissionFile,
    state_dir: &Path,
) -> Result<(), RunError> {
    let mut goals: Vec<Vec2> = Vec::new();
    for i in 0..mission.item.len() {
        let g = mission.target(i, cfg);
        if !goals.contains(&g) {
            goals.push(g);
        }
    }
    let store = Store::open(state_dir).map_err(|e| RunError::Other(e.to_string()))?;
    for g in goals {
        let key = ValueKey::new(flow, &cfg.mpc, g);
        let store = store.clone();
        tracing::info!(goal = ?g, "value table for the goal");
        tokio::task::spawn_blocking(move || value_table(key, Some(&store)))
            .await
            .map_err(|e| RunError::Other(e.to_string()))?
            .map_err(|e| RunError::Other(e.to_string()))?;
    }
    Ok(())
}

/// The guidance's state directory in the output directory (reset before each flight).
const STATE_DIR: &str = "state";

/// Refuses what the runner's own ground station cannot fly.
pub fn check_runnable(cfg: &Config) -> Result<(), RunError> {
    let vehicle_key = cfg
        .vehicle
        .signing
        .as_ref()
        .and_then(|s| s.key_file.as_deref());
    if let Some(g) = &cfg.guidance.signing {
        // Its built-in ground station and the guidance sign on the vehicle's key.
        if vehicle_key != Some(g.key_file.as_str()) {
            return Err(RunError::Other(
                "invalid `guidance.signing.key_file`: flowguide-mission signs everything on \
                 the vehicle's key; set `vehicle.signing.key_file` to the same file"
                    .into(),
            ));
        }
    }
    Ok(())
}

/// The config's forecast with its epoch, loaded once for a run and handed to each part of it
/// (a gridded file is opened once, not per part).
pub fn load_flow(cfg: &Config) -> Result<LoadedFlow, RunError> {
    cfg.load_flow().map_err(|e| RunError::Other(e.to_string()))
}

/// The current the vehicle drifts in: `[plant_flow]` beside the `forecast` (read about its
/// epoch), or the forecast itself (bitwise) when the config has none.
pub fn load_plant(cfg: &Config, forecast: &LoadedFlow) -> Result<Perturbed<Flow>, RunError> {
    cfg.load_vehicle_flow(forecast)
        .map_err(|e| RunError::Other(e.to_string()))
}

/// Flies `mission` with `cfg` (validated) and writes the outputs into `opts.out_dir`.
pub async fn run(
    cfg: &Config,
    mission: &MissionFile,
    opts: &RunnerOptions,
) -> Result<MissionSummary, RunError> {
    check_runnable(cfg)?;
    let forecast = load_flow(cfg)?;
    let truth = load_plant(cfg, &forecast)?;
    let flow = forecast.flow;
    let flight = fly_mission(cfg, &flow, &truth, mission, opts, Pilot::Guidance, "").await?;
    let targets: Vec<Vec2> = (0..mission.item.len())
        .map(|i| mission.target(i, cfg))
        .collect();
    let same_goal = targets.iter().all(|t| t == &targets[0]);
    // The value table towards the last item, as the guidance used it (from its state
    // directory, where it built it during the flight).
    let table = match cfg.mpc.terminal.kind {
        TerminalKind::Value => {
            let store = Store::open(&opts.out_dir.join(STATE_DIR))
                .map_err(|e| RunError::Other(e.to_string()))?;
            let goal = *targets.last().expect("a mission has an item");
            Some(
                value_table(ValueKey::new(&flow, &cfg.mpc, goal), Some(&store))
                    .map_err(|e| RunError::Other(e.to_string()))?,
            )
        }
        TerminalKind::None => None,
    };
    let (score, records) = score(
        cfg,
        &flow,
        &truth,
        mission,
        &flight.frames,
        Pilot::Guidance,
        table.as_deref(),
    )?;
    let reference = same_goal.then(|| {
        let mut rc = cfg.clone();
        rc.scenario.start = score.start;
        rc.scenario.t0 = score.t_start;
        rc.scenario.goal = targets[0];
        rc.scenario.duration = mission.duration;
        // Offline, in the same forecast and truth as the vehicle's ([plant_flow]).
        rc.load_flow()
            .and_then(|f| {
                rc.run_closed_loop_with(f, table.clone(), &NoClock, false, &mut |_, _| {})
            })
            .map(|cl| cl.run.summary)
            .map_err(|e| RunError::Other(e.to_string()))
    });
    let reference = reference.transpose()?;
    let j_total_ratio = reference
        .as_ref()
        .map(|r| score.summary.j_total / r.j_total);
    let png = trajectory_png(&flow, &cfg.mpc, &cfg.scenario, &records)
        .map_err(|e| RunError::Other(e.to_string()))?;
    write(&opts.out_dir.join("track.png"), &png)?;
    let track = serde_json::to_vec(&records).expect("records serialize");
    write(&opts.out_dir.join("track.json"), &track)?;
    let summary = MissionSummary {
        mission: score,
        reference,
        j_total_ratio,
        guidance: flight.guidance.unwrap_or_default(),
        vehicle: flight.vehicle,
        reached: flight.reached,
        mission_current: flight.mission_current,
        statustext: flight.statustext,
    };
    let json = serde_json::to_vec_pretty(&summary).expect("summary serializes");
    write(&opts.out_dir.join("summary.json"), &json)?;
    Ok(summary)
}

/// Starts the vehicle (and with [`Pilot::Guidance`] the guidance) in this process, flies
/// `mission` with `pilot` for its duration, stops them and reads the vehicle's `.tlog` back.
/// The vehicle drifts in `truth` ([`load_plant`]), the guidance plans in `flow`. Writes
/// `vehicle.tlog` (and `guidance.tlog`) into `opts.out_dir`; `label` prefixes the progress
/// bar.
pub async fn fly_mission(
    cfg: &Config,
    flow: &Flow,
    truth: &Perturbed<Flow>,
    mission: &MissionFile,
    opts: &RunnerOptions,
    pilot: Pilot,
    label: &str,
) -> Result<Flight, RunError> {
    let out = &opts.out_dir;
    std::fs::create_dir_all(out).map_err(io(format!("cannot create {}", out.display())))?;
    let state_dir = out.join(STATE_DIR);
    if state_dir.exists() {
        std::fs::remove_dir_all(&state_dir).map_err(io("cannot reset the state directory"))?;
    }
    if pilot == Pilot::Guidance && cfg.mpc.terminal.kind == TerminalKind::Value {
        prepare_value_tables(cfg, flow, mission, &state_dir).await?;
    }
    let runner = UdpLink::bind(local("udpin:127.0.0.1:0"))
        .await
        .map_err(io("runner link"))?;
    let runner_port = runner.local_addr().map_err(io("runner link"))?.port();
    let companion_port = free_udp_port().map_err(io("companion link"))?;
    let gcs_eps: Vec<Endpoint> = opts
        .gcs
        .iter()
        .cloned()
        .chain([local(&format!("udpout:127.0.0.1:{runner_port}"))])
        .collect();
    let vehicle_tlog = out.join("vehicle.tlog");
    let vt = TlogWriter::create(&vehicle_tlog).map_err(io("cannot create vehicle.tlog"))?;
    let (stop_tx, stop_rx) = watch::channel(false);
    let stopped = |mut rx: watch::Receiver<bool>| async move {
        let _ = rx.wait_for(|&s| s).await;
    };

    // Vehicle and guidance each get a thread and a runtime of their own, as separate
    // processes would, so neither's work delays the other's clock.
    let vcfg = cfg.clone();
    let vflow = truth.clone();
    let vfaults = opts.faults.clone();
    let vsigning = opts.signing.clone();
    let vstop = stopped(stop_rx.clone());
    let (gcs_eps, comp_port) = (gcs_eps, companion_port);
    let vehicle = std::thread::spawn(move || {
        own_runtime().block_on(async move {
            let mut gcs_links = Vec::new();
            for e in gcs_eps {
                gcs_links.push(UdpLink::bind(e).await.map_err(io("vehicle link"))?);
            }
            let companion = UdpLink::bind(local(&format!("udpin:127.0.0.1:{comp_port}")))
                .await
                .map_err(io("vehicle link"))?;
            let links = Links {
                gcs: gcs_links,
                companion: Some(companion),
            };
            // No state directory: every run starts without a stored mission.
            let options = RunOptions {
                late_after_s: vcfg.mpc.dt * vcfg.frames.time_scale_s,
                faults: vfaults,
                signing: vsigning,
                ..Default::default()
            };
            let vehicle = vcfg.vehicle_config();
            flowguide_vehicle::run(&vflow, &vehicle, links, Some(vt), options, vstop)
                .await
                .map_err(|e| RunError::Other(e.to_string()))
        })
    });

    let guidance = if pilot == Pilot::Guidance {
        let gt = TlogWriter::create(&out.join("guidance.tlog"))
            .map_err(io("cannot create guidance.tlog"))?;
        let store = Store::open(&state_dir).map_err(|e| RunError::Other(e.to_string()))?;
        // With the vehicle's key the guidance signs on it and wants the vehicle signed.
        let mut gcfg = cfg.clone();
        let signing = match &opts.signing.key {
            Some(key) => {
                let settings = gcfg.guidance.signing.get_or_insert(SigningSettings {
                    key_file: String::new(),
                    link_id: 0,
                    accept_unsigned_vehicle: false,
                });
                Some(Signing {
                    key: key.clone(),
                    link_id: settings.link_id,
                    state: store
                        .load_signing()
                        .map_err(|e| RunError::Other(e.to_string()))?,
                })
            }
            None => None,
        };
        let g = store
            .restore(flow.clone(), &gcfg.guidance_config())
            .map_err(|e| RunError::Other(e.to_string()))?
            .with_value_tables(flow.clone());
        let gstop = stopped(stop_rx.clone());
        Some(std::thread::spawn(move || {
            own_runtime().block_on(async move {
                let glink = UdpLink::bind(local(&format!("udpout:127.0.0.1:{companion_port}")))
                    .await
                    .map_err(|e| RunError::Other(format!("guidance link: {e}")))?;
                flowguide_guidance::run(g, Some(store), glink, Some(gt), signing, gstop)
                    .await
                    .map_err(|e| RunError::Other(e.to_string()))
            })
        }))
    } else {
        None
    };

    let (mut gcs, reader) = Gcs::start(runner, opts.signing.key.clone());
    let flown = fly(&mut gcs, cfg, mission, opts.progress, pilot, label).await;
    let _ = stop_tx.send(true);
    reader.abort();
    let vehicle = join(vehicle, "vehicle")??;
    let guidance = match guidance {
        Some(h) => Some(join(h, "guidance")??.guidance),
        None => None,
    };
    flown?;
    let (frames, _) = tlog::read(&vehicle_tlog).map_err(io("cannot read vehicle.tlog"))?;
    Ok(Flight {
        frames,
        vehicle,
        guidance,
        reached: gcs.reached,
        mission_current: gcs.current,
        statustext: gcs.statustext,
    })
}

fn local(p: &str) -> Endpoint {
    p.parse().expect("literal endpoint")
}

fn own_runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("a current-thread runtime builds")
}

/// A UDP port free right now on 127.0.0.1 (the vehicle binds it a moment later).
fn free_udp_port() -> std::io::Result<u16> {
    Ok(std::net::UdpSocket::bind("127.0.0.1:0")?
        .local_addr()?
        .port())
}

fn join<T>(h: std::thread::JoinHandle<T>, what: &str) -> Result<T, RunError> {
    h.join()
        .map_err(|_| RunError::Other(format!("the {what} thread panicked")))
}

/// Writes `bytes` to `path` atomically.
pub(crate) fn write(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    flowguide_io::fsio::write_atomic(path, bytes)
        .map_err(io(format!("cannot write {}", path.display())))
}
