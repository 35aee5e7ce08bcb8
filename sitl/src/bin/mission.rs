//! `flowguide-mission`: one whole SITL mission in one command (vehicle + guidance + a ground
//! station role), with the ports left open for a GCS to watch.
//!
//! Exit codes: 0 success, 2 bad input (flag, config or mission field named), 1 anything else.

use std::path::PathBuf;

use clap::Parser;
use flowguide_sitl::args;
use flowguide_sitl::compare::compare;
use flowguide_sitl::mission_run::{run, MissionFile, RunnerOptions};

/// Fly a mission file on the bundled SITL vehicle and score it like `flowguide simulate`.
#[derive(Debug, Parser)]
#[command(name = "flowguide-mission", version)]
struct Args {
    /// The mission (TOML: `duration` and `[[item]]`s), e.g. config/missions/station-keep.toml.
    mission: PathBuf,
    /// Run configuration (flow, mpc, frames, vehicle, scenario.start).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output directory: vehicle.tlog, guidance.tlog, track.png, summary.json (with
    /// --compare: compare.json, compare.csv, compare.png, and auto/, guidance/ with the tlogs).
    #[arg(long, default_value = "out/mission")]
    out: PathBuf,
    /// Fly the mission twice, in AUTO (the vehicle's own navigation, no guidance) and with the
    /// guidance, each for the mission's duration, and print the two side by side.
    #[arg(long)]
    compare: bool,
    /// Ground-station links the vehicle also serves (repeat); default udpout:127.0.0.1:14550.
    #[arg(long = "gcs")]
    gcs: Vec<String>,
    /// Vehicle time per wall time (overrides `vehicle.speedup`).
    #[arg(long)]
    speedup: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    no_progress: bool,
    #[command(flatten)]
    faults: args::FaultArgs,
    #[command(flatten)]
    sensing: args::SensingArgs,
}

fn main() {
    flowguide_io::logging::init();
    if let Err((code, e)) = real_main(Args::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(code);
    }
}

fn real_main(args: Args) -> Result<(), (i32, anyhow::Error)> {
    let input = |e: String| (2, anyhow::anyhow!(e));
    let cfg = args::config(args.config.as_deref(), args.speedup, &args.sensing)
        .map_err(|e| (e.exit_code(), anyhow::anyhow!(e)))?;
    let text = std::fs::read_to_string(&args.mission).map_err(|e| {
        (
            2,
            anyhow::anyhow!("cannot read mission {}: {e}", args.mission.display()),
        )
    })?;
    let mission = MissionFile::from_toml_str(&text).map_err(|e| {
        input(format!(
            "cannot parse mission {}: {e}",
            args.mission.display()
        ))
    })?;
    mission
        .validate(&cfg)
        .map_err(|e| input(format!("mission {}: {e}", args.mission.display())))?;
    let gcs = args::gcs_endpoints(&args.gcs).map_err(input)?;
    let urls: Vec<String> = gcs.iter().map(|e| e.to_string()).collect();
    let opts = RunnerOptions {
        gcs,
        out_dir: args.out.clone(),
        progress: !args.no_progress,
        faults: args.faults.settings().map_err(|e| input(e.to_string()))?,
        signing: args::vehicle_signing(&cfg).map_err(input)?,
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| (1, e.into()))?;
    eprintln!(
        "flying {} at speedup {} (GCS links: {}); outputs in {}",
        args.mission.display(),
        cfg.vehicle.speedup,
        urls.join(", "),
        args.out.display()
    );
    if args.compare {
        let name = args.mission.display().to_string();
        let c = rt
            .block_on(compare(&cfg, &mission, &opts, &name))
            .map_err(|e| (1, anyhow::anyhow!(e)))?;
        print!("{}", c.table());
        return Ok(());
    }
    let s = rt
        .block_on(run(&cfg, &mission, &opts))
        .map_err(|e| (1, anyhow::anyhow!(e)))?;
    let m = &s.mission.summary;
    println!(
        "mission: {} steps from t = {:.3} at ({:.3}, {:.3})",
        m.steps, s.mission.t_start, s.mission.start[0], s.mission.start[1]
    );
    println!("{:<22} {:>12} {:>12}", "", "mission", "simulate");
    let r = s.reference.as_ref();
    let row = |name: &str, a: f64, b: Option<f64>| {
        let b = b
            .map(|b| format!("{b:12.5}"))
            .unwrap_or_else(|| format!("{:>12}", "-"));
        println!("{name:<22} {a:12.5} {b}");
    };
    row("j_total", m.j_total, r.map(|r| r.j_total));
    row("j_state", m.j_state, r.map(|r| r.j_state));
    row("j_control", m.j_control, r.map(|r| r.j_control));
    row("energy", m.energy, r.map(|r| r.energy));
    row("final_error", m.final_error, r.map(|r| r.final_error));
    if let Some(q) = s.j_total_ratio {
        println!("j_total ratio (mission / simulate): {q:.4}");
    }
    // The value table's predictions of what was left to pay, against what was spent.
    for c in m.to_go.iter().flatten() {
        println!("{c}");
    }
    println!(
        "guidance: {} solves, {} missed deadlines, max solve {:.3} ms; vehicle: max setpoint lag {:.3} s, {} late, {} timeouts, {} frames dropped",
        s.guidance.solves,
        s.guidance.missed_deadlines,
        s.guidance.max_solve_ms,
        s.vehicle.max_setpoint_lag_s,
        s.vehicle.late_setpoints,
        s.vehicle.setpoint_timeouts,
        s.vehicle.frames_dropped
    );
    if !cfg.vehicle.sensing.exact() {
        let g = &cfg.vehicle.sensing;
        println!(
            "position fixes: {} sent (noise {} m per axis, one every {} s; 0 = every report); {} predicted steps, {} stops without a report",
            s.vehicle.fixes_sent,
            g.noise_m,
            g.fix_interval_s,
            s.guidance.predicted_steps,
            s.guidance.report_stops
        );
    }
    for (seq, tau) in &s.reached {
        println!("reached item {seq} at vehicle time {tau:.1} s");
    }
    Ok(())
}
