//! `graspd-agent run | check | sim-hand`: parse the command line, load the config, start logging, go.

use clap::{Arg, ArgAction, Command};
use graspd_agent::check::check;
use graspd_agent::config::{AgentConfig, LogConfig, LogFormat};
use graspd_agent::hand::controller::{Behaviour, DropMode, SimController};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

fn cli() -> Command {
    let config = || {
        Arg::new("config")
            .long("config")
            .short('c')
            .required(true)
            .value_parser(clap::value_parser!(PathBuf))
            .help("agent config (TOML)")
    };
    Command::new("graspd-agent")
        .version(env!("CARGO_PKG_VERSION"))
        .about("On-robot agent: stereo or RGB-D frames -> graspd -> safety checks -> three-finger or parallel-jaw hand")
        .subcommand_required(true)
        .subcommand(
            Command::new("run")
                .about("run the control loop until SIGINT/SIGTERM")
                .arg(config()),
        )
        .subcommand(
            Command::new("check")
                .about("validate the config and reach the camera, the service and the hand once")
                .arg(config()),
        )
        .subcommand(
            Command::new("sim-hand")
                .about("play a hand controller (line protocol over TCP) for tests and demos")
                .arg(
                    Arg::new("listen")
                        .long("listen")
                        .required(true)
                        .value_parser(clap::value_parser!(SocketAddr)),
                )
                .arg(
                    Arg::new("delay-ms")
                        .long("delay-ms")
                        .default_value("0")
                        .value_parser(clap::value_parser!(u64))
                        .help("simulated motion time before a grasp is acknowledged"),
                )
                .arg(
                    Arg::new("reply-delay-ms")
                        .long("reply-delay-ms")
                        .default_value("0")
                        .value_parser(clap::value_parser!(u64))
                        .help("delay before every other reply"),
                )
                .arg(
                    Arg::new("refuse")
                        .long("refuse")
                        .action(ArgAction::SetTrue)
                        .help("refuse every grasp"),
                )
                .arg(
                    Arg::new("max-opening-m")
                        .long("max-opening-m")
                        .value_parser(clap::value_parser!(f64))
                        .help("a parallel gripper's stroke, m: refuse parallel grasps opening wider"),
                )
                .arg(
                    Arg::new("drop")
                        .long("drop")
                        .default_value("none")
                        .value_parser(clap::value_parser!(DropMode))
                        .help("leave commands unanswered: none, grasps or all"),
                ),
        )
}

fn init_logs(log: &LogConfig) {
    let filter = tracing_subscriber::EnvFilter::try_from_env("GRASPD_AGENT_LOG")
        .or_else(|_| tracing_subscriber::EnvFilter::try_new(&log.filter))
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    let _ = match log.format {
        LogFormat::Json => builder.json().try_init(),
        LogFormat::Text => builder.try_init(),
    };
}

async fn shutdown_signal() {
    let interrupt = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        () = interrupt => tracing::info!("SIGINT: stopping"),
        () = terminate => tracing::info!("SIGTERM: stopping"),
    }
}

fn load(matches: &clap::ArgMatches) -> Result<AgentConfig, String> {
    let path = matches
        .get_one::<PathBuf>("config")
        .ok_or_else(|| "--config is required".to_string())?;
    AgentConfig::load(path).map_err(|e| e.to_string())
}

async fn main_async(matches: clap::ArgMatches) -> Result<ExitCode, String> {
    match matches.subcommand() {
        Some(("run", m)) => {
            let config = load(m)?;
            init_logs(&config.log);
            let agent = graspd_agent::run::start(&config)
                .await
                .map_err(|e| e.to_string())?;
            shutdown_signal().await;
            let summary = agent.stop().await.map_err(|e| e.to_string())?;
            tracing::info!(?summary.counts, hand_opened = summary.hand_opened, "exiting");
            Ok(ExitCode::SUCCESS)
        }
        Some(("check", m)) => {
            let config = load(m)?;
            init_logs(&config.log);
            let report = check(&config).await;
            let mut ok = true;
            for probe in &report {
                match &probe.outcome {
                    Ok(detail) => println!("ok    {:<8} {detail}", probe.name),
                    Err(detail) => {
                        ok = false;
                        println!("FAIL  {:<8} {detail}", probe.name);
                    }
                }
            }
            Ok(if ok { ExitCode::SUCCESS } else { ExitCode::from(1) })
        }
        Some(("sim-hand", m)) => {
            init_logs(&LogConfig::default());
            let listen = *m
                .get_one::<SocketAddr>("listen")
                .ok_or_else(|| "--listen is required".to_string())?;
            let ms = |name: &str| Duration::from_millis(m.get_one::<u64>(name).copied().unwrap_or(0));
            let behaviour = Behaviour {
                grasp_delay: ms("delay-ms"),
                reply_delay: ms("reply-delay-ms"),
                refuse_grasps: m.get_flag("refuse"),
                drop: m.get_one::<DropMode>("drop").copied().unwrap_or_default(),
                max_opening_m: m.get_one::<f64>("max-opening-m").copied(),
            };
            if let Some(stroke) = behaviour.max_opening_m
                && !(stroke.is_finite() && stroke > 0.0)
            {
                return Err(format!(
                    "--max-opening-m {stroke}: must be a positive number of metres"
                ));
            }
            let controller = SimController::spawn(listen, behaviour.clone())
                .await
                .map_err(|e| format!("sim-hand cannot listen on {listen}: {e}"))?;
            // The bound address on stdout (port 0 picks one): scripts and tests read this line.
            println!("sim-hand listening on {}", controller.addr());
            tracing::info!(addr = %controller.addr(), ?behaviour, "sim-hand ready");
            shutdown_signal().await;
            controller.shutdown().await;
            Ok(ExitCode::SUCCESS)
        }
        _ => Err("unknown subcommand".into()),
    }
}

fn main() -> ExitCode {
    let matches = cli().get_matches();
    let runtime = match tokio::runtime::Builder::new_multi_thread().enable_all().build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("graspd-agent: cannot start the runtime: {e}");
            return ExitCode::from(2);
        }
    };
    match runtime.block_on(main_async(matches)) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("graspd-agent: {e}");
            ExitCode::from(2)
        }
    }
}
