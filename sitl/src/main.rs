//! `flowguide-sitl`: the bundled vehicle. Flow + commanded velocity over MAVLink, until Ctrl-C.
//!
//! Exit codes: 0 success, 2 bad input (flag or config field named), 1 anything else.

use std::path::PathBuf;

use clap::Parser;
use flowguide::cli::CliError;
use flowguide::link::tlog::TlogWriter;
use flowguide::link::udp::{Endpoint, UdpLink};
use flowguide_sitl::args;
use flowguide_sitl::node::{run, Links, RunOptions};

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
    #[command(flatten)]
    faults: args::FaultArgs,
}

fn main() {
    flowguide::cli::init_logging();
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
    let fail = |e: CliError| (e.exit_code(), anyhow::anyhow!(e));
    let cfg = args::config(args.config.as_deref(), args.speedup).map_err(fail)?;
    let gcs = args::gcs_endpoints(&args.gcs).map_err(fail)?;
    let faults = args.faults.settings().map_err(fail)?;
    let companion: Endpoint = args
        .companion
        .parse()
        .map_err(|e| input(format!("--companion: {e}")))?;
    let tlog = match &args.tlog {
        Some(p) => Some(
            TlogWriter::create(p)
                .map_err(|e| (1, anyhow::anyhow!("cannot create {}: {e}", p.display())))?,
        ),
        None => None,
    };
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| (1, e.into()))?;
    rt.block_on(async {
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
            faults,
        };
        let shutdown = async {
            let _ = tokio::signal::ctrl_c().await;
        };
        let flow = cfg.flow;
        let report = run(&flow, &cfg, links, tlog, options, shutdown).await;
        eprintln!(
            "vehicle stopped at {:.1} s: {} frames in ({} dropped), {} setpoints applied, {} timeouts",
            report.tau_s,
            report.frames_in,
            report.frames_dropped,
            report.setpoints_applied,
            report.setpoint_timeouts
        );
        Ok(())
    })
}
