//! `flowguide-sitl`: the bundled vehicle. Flow + commanded velocity over MAVLink, until Ctrl-C.
//!
//! `--vehicles K` runs K vehicles in one process, system ids `--sysid`, `--sysid` + 1, ...;
//! vehicle k (from 0) uses every given link port plus k (companion and ground-station links),
//! writes its `.tlog` to `NAME.sysN.tlog` and keeps its mission in `STATE_DIR/sysN`. Each
//! vehicle is one task on the same thread. The mission a vehicle holds persists in its state
//! directory (`--state-dir`, default `vehicle.state_dir`, `./flowguide-sitl-state`).
//!
//! Exit codes: 0 success, 2 bad input (flag or config field named), 1 anything else.

use std::path::PathBuf;

use clap::Parser;
use flowguide_mavlink::tlog::TlogWriter;
use flowguide_mavlink::udp::{Endpoint, UdpLink};
use flowguide_sitl::args;
use flowguide_vehicle::{run, Links, RunOptions};

/// The bundled SITL vehicle: an ArduPilot-Rover-like surface boat in the double gyre.
#[derive(Debug, Parser)]
#[command(name = "flowguide-sitl", version)]
struct Args {
    /// TOML configuration (flow, frames, vehicle, scenario.start); defaults are the paper's.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Ground-station link (repeat for several).
    #[arg(long = "gcs")]
    gcs: Vec<String>,
    /// Companion-computer link (where `flowguide guide` connects).
    #[arg(long, default_value = "udpin:127.0.0.1:14551")]
    companion: String,
    /// Vehicle time per wall time (overrides `vehicle.speedup`).
    #[arg(long)]
    speedup: Option<f64>,
    /// Write every frame in and out to this pymavlink `.tlog` (vehicle-time stamps).
    #[arg(long)]
    tlog: Option<PathBuf>,
    /// System id of the (first) vehicle.
    #[arg(long, default_value_t = flowguide_vehicle::autopilot::SYS)]
    sysid: u8,
    /// Number of vehicles (see the module doc for their ports and ids).
    #[arg(long, default_value_t = 1)]
    vehicles: u16,
    /// Where the mission persists across restarts (overrides `vehicle.state_dir`).
    #[arg(long)]
    state_dir: Option<PathBuf>,
    #[command(flatten)]
    faults: args::FaultArgs,
    #[command(flatten)]
    sensing: args::SensingArgs,
}

/// `e` with its port moved up by `k`.
fn shifted(e: &Endpoint, k: u16) -> Result<Endpoint, String> {
    let mut e = e.clone();
    let port = e
        .addr
        .port()
        .checked_add(k)
        .ok_or_else(|| format!("--vehicles: port {} + {k} is beyond 65535", e.addr.port()))?;
    e.addr.set_port(port);
    Ok(e)
}

fn main() {
    flowguide_io::logging::init();
    match real_main(Args::parse()) {
        Ok(()) => {}
        Err((code, e)) => {
            eprintln!("error: {e:#}");
            std::process::exit(code);
        }
    }
}

fn real_main(args: Args) -> Result<(), (i32, anyhow::Error)> {
    let input = |e: String| (2, anyhow::anyhow!(e));
    let cfg = args::config(args.config.as_deref(), args.speedup, &args.sensing)
        .map_err(|e| (e.exit_code(), anyhow::anyhow!(e)))?;
    let forecast = cfg
        .load_flow()
        .map_err(|e| (e.exit_code(), anyhow::anyhow!(e)))?;
    // The vehicle drifts in the truth: `[plant_flow]` (read about the forecast's epoch), or
    // the `[flow]` itself.
    let flow = cfg
        .load_vehicle_flow(&forecast)
        .map_err(|e| (e.exit_code(), anyhow::anyhow!(e)))?;
    let gcs = args::gcs_endpoints(&args.gcs).map_err(input)?;
    let faults = args.faults.settings().map_err(|e| input(e.to_string()))?;
    let signing = args::vehicle_signing(&cfg).map_err(input)?;
    let companion: Endpoint = args
        .companion
        .parse()
        .map_err(|e| input(format!("--companion: {e}")))?;
    if args.vehicles == 0 || args.sysid == 0 || args.sysid as u32 + args.vehicles as u32 > 255 {
        return Err(input(format!(
            "--sysid {} --vehicles {}: system ids must be 1-254",
            args.sysid, args.vehicles
        )));
    }
    let several = args.vehicles > 1;
    let state_dir = args
        .state_dir
        .clone()
        .unwrap_or_else(|| PathBuf::from(&cfg.vehicle.state_dir));
    let mut plans = Vec::new();
    for k in 0..args.vehicles {
        let sys = args.sysid + k as u8;
        let gcs: Vec<Endpoint> = gcs
            .iter()
            .map(|e| shifted(e, k))
            .collect::<Result<_, _>>()
            .map_err(input)?;
        let companion = shifted(&companion, k).map_err(input)?;
        let tlog = match &args.tlog {
            Some(p) => {
                let p = if several {
                    flowguide_io::fsio::tagged(p, &format!("sys{sys}"))
                } else {
                    p.clone()
                };
                Some(
                    TlogWriter::create(&p)
                        .map_err(|e| (1, anyhow::anyhow!("cannot create {}: {e}", p.display())))?,
                )
            }
            None => None,
        };
        let dir = if several {
            state_dir.join(format!("sys{sys}"))
        } else {
            state_dir.clone()
        };
        plans.push((sys, gcs, companion, tlog, dir));
    }
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| (1, e.into()))?;
    // The vehicles' tasks borrow the flow and the config for the life of the process.
    let cfg: &'static flowguide_config::Config = Box::leak(Box::new(cfg));
    let vehicle: &'static _ = Box::leak(Box::new(cfg.vehicle_config()));
    let tasks = tokio::task::LocalSet::new();
    tasks.block_on(&rt, async {
        let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
        let mut runs = Vec::new();
        for (sys, gcs, companion, tlog, dir) in plans {
            let mut links = Links {
                gcs: Vec::new(),
                companion: None,
            };
            for e in gcs {
                let l = UdpLink::bind(e.clone())
                    .await
                    .map_err(|err| (1, anyhow::anyhow!("cannot open {e}: {err}")))?;
                links.gcs.push(l);
            }
            links.companion = Some(
                UdpLink::bind(companion.clone())
                    .await
                    .map_err(|err| (1, anyhow::anyhow!("cannot open {companion}: {err}")))?,
            );
            let options = RunOptions {
                late_after_s: cfg.mpc.dt * cfg.frames.time_scale_s,
                faults: faults.clone(),
                sys,
                state_dir: Some(dir),
                signing: signing.clone(),
            };
            let mut rx = stop_rx.clone();
            let shutdown = async move {
                let _ = rx.wait_for(|&s| s).await;
            };
            let flow = flow.clone();
            runs.push(tokio::task::spawn_local(async move {
                (sys, run(&flow, vehicle, links, tlog, options, shutdown).await)
            }));
        }
        tokio::task::spawn_local(async move {
            let _ = tokio::signal::ctrl_c().await;
            let _ = stop_tx.send(true);
        });
        for r in runs {
            let (sys, report) = r
                .await
                .map_err(|e| (1, anyhow::anyhow!("a vehicle task failed: {e}")))?;
            // A stored mission that no longer reads is bad input, named by its file.
            let report = report.map_err(|e| (2, anyhow::anyhow!(e)))?;
            let who = if several {
                format!("vehicle {sys}")
            } else {
                "vehicle".into()
            };
            eprintln!(
                "{who} stopped at {:.1} s: {} frames in ({} dropped, {} undecodable), {} setpoints applied, {} timeouts",
                report.tau_s,
                report.frames_in,
                report.frames_dropped,
                report.frames_undecodable,
                report.setpoints_applied,
                report.setpoint_timeouts
            );
            for l in report.signing.iter().filter(|l| l.signed_out + l.refused() > 0) {
                eprintln!(
                    "{who} signing on {}: {} sent signed, {} accepted, refused {} unsigned, {} bad signatures, {} replays, {} SETUP_SIGNING",
                    l.link, l.signed_out, l.accepted, l.unsigned_refused, l.bad_signature, l.replayed, l.setup_refused
                );
            }
        }
        Ok(())
    })
}
