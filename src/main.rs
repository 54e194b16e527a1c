//! The `graspd` command: `graspd serve` runs the HTTP service, `graspd plan IMAGE [--param value ...]`
//! prints a grasp database, `graspd openapi` prints the service's OpenAPI document.
//!
//! Thin by design: parse the command line into the library's types, run, print. Every failure is
//! one line on stderr and a non-zero exit code (1 for input the planner refuses, 2 for usage).

use clap::{Arg, ArgAction, ArgMatches, Command};
use graspd::cancel::Cancel;
use graspd::decode::DecodeLimits;
use graspd::params::{PARAMETERS, PlanParams};
use graspd::pipeline::{PlanBytes, plan_bytes_cancellable};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

fn cli() -> Command {
    let mut plan = Command::new("plan")
        .about("Plan grasps for the object in IMAGE and print the grasp database as JSON")
        .arg(
            Arg::new("image")
                .value_name("IMAGE")
                .required(true)
                .value_parser(clap::value_parser!(PathBuf)),
        )
        .arg(
            Arg::new("mask")
                .long("mask")
                .value_name("FILE")
                .value_parser(clap::value_parser!(PathBuf))
                .help(
                    "client segmentation: a label image of the same size (each distinct non-zero value one object)",
                ),
        )
        .arg(
            Arg::new("background")
                .long("background")
                .value_name("FILE")
                .value_parser(clap::value_parser!(PathBuf))
                .help("a picture of the empty scene (same camera, same size): objects are what differs from it"),
        )
        .arg(
            Arg::new("overlay")
                .long("overlay")
                .value_name("OUT.png")
                .value_parser(clap::value_parser!(PathBuf))
                .help("also write the overlay picture (PNG) to this file"),
        )
        .arg(
            Arg::new("compact")
                .long("compact")
                .action(ArgAction::SetTrue)
                .help("print the JSON on one line instead of indented"),
        )
        .arg(
            Arg::new("max_pixels")
                .long("max-pixels")
                .value_name("N")
                .value_parser(clap::value_parser!(u64).range(1..))
                .help("refuse images with more pixels than this [default: 40000000]"),
        )
        .arg(
            Arg::new("max_side_px")
                .long("max-side-px")
                .value_name("N")
                .value_parser(clap::value_parser!(u32).range(1..))
                .help("refuse images wider or taller than this [default: 8192]"),
        );
    for spec in PARAMETERS {
        plan = plan.arg(
            Arg::new(spec.name)
                .long(spec.flag())
                .value_name("VALUE")
                .allow_negative_numbers(true)
                .help(spec.help()),
        );
    }
    let serve = Command::new("serve")
        .about("Run the HTTP planning service (default 127.0.0.1:8080)")
        .after_help(
            "Settings: defaults, then --config FILE (TOML), then GRASPD_* environment variables, \
             then these flags. See README.md for every key.",
        )
        .arg(
            Arg::new("config")
                .long("config")
                .value_name("FILE")
                .value_parser(clap::value_parser!(PathBuf))
                .help("settings file (TOML); unknown keys are an error"),
        )
        .arg(
            Arg::new("bind")
                .long("bind")
                .value_name("ADDR")
                .help("address to listen on [default: 127.0.0.1:8080]"),
        )
        .arg(
            Arg::new("log_format")
                .long("log-format")
                .value_name("FORMAT")
                .value_parser(["text", "json"])
                .help("log lines as text or JSON [default: text]"),
        )
        .arg(
            Arg::new("log_filter")
                .long("log-filter")
                .value_name("FILTER")
                .help("tracing filter, e.g. info or graspd=debug [default: info]"),
        );
    Command::new("graspd")
        .version(env!("CARGO_PKG_VERSION"))
        .about("Grasp planning for three-finger hands from images of planar objects")
        .subcommand_required(true)
        .arg_required_else_help(true)
        .subcommand(serve)
        .subcommand(plan)
        .subcommand(Command::new("openapi").about("Print the service's OpenAPI 3.1 document (JSON)"))
}

fn main() -> ExitCode {
    let matches = match cli().try_get_matches() {
        Ok(m) => m,
        Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            // Bare `graspd`: the full help, but as a usage failure.
            let _ = e.print();
            return ExitCode::from(2);
        }
        Err(e) if !e.use_stderr() => {
            // --help and --version: print in full.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // Usage errors keep to one line, like every other failure.
            let rendered = e.render().to_string();
            let first = rendered.lines().next().unwrap_or("invalid arguments");
            let first = first.trim_start_matches("error: ");
            eprintln!("graspd: error: {first} (see `graspd --help`)");
            return ExitCode::from(2);
        }
    };
    let result = match matches.subcommand() {
        Some(("plan", m)) => run_plan(m),
        Some(("serve", m)) => run_serve(m),
        Some(("openapi", _)) => print_stdout(&openapi_json()),
        _ => Err("unknown command (try `graspd --help`)".to_string()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("graspd: error: {message}");
            ExitCode::from(1)
        }
    }
}

fn run_plan(m: &ArgMatches) -> Result<(), String> {
    let pairs: Vec<(&str, &str)> = PARAMETERS
        .iter()
        .filter_map(|spec| m.get_one::<String>(spec.name).map(|v| (spec.name, v.as_str())))
        .collect();
    let params = PlanParams::from_pairs(pairs).map_err(|e| e.to_string())?;
    let mut limits = DecodeLimits::default();
    if let Some(&n) = m.get_one::<u64>("max_pixels") {
        limits.max_pixels = n;
    }
    if let Some(&n) = m.get_one::<u32>("max_side_px") {
        limits.max_side_px = n;
    }
    let read =
        |path: &PathBuf| std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()));
    let image_path = m.get_one::<PathBuf>("image").expect("IMAGE is required by clap");
    let image_bytes = read(image_path)?;
    let mask_bytes = m.get_one::<PathBuf>("mask").map(read).transpose()?;
    let background_bytes = m.get_one::<PathBuf>("background").map(read).transpose()?;
    let parts = PlanBytes {
        image: &image_bytes,
        mask: mask_bytes.as_deref(),
        background: background_bytes.as_deref(),
    };
    let plan = plan_bytes_cancellable(parts, &params, &limits, &Cancel::default())
        .map_err(|e| format!("{}: {e}", image_path.display()))?
        .ok_or("the plan was cancelled")?;
    if let Some(out) = m.get_one::<PathBuf>("overlay") {
        let png = graspd::overlay::encode_png(&graspd::overlay::render(&plan.gray, &plan.database));
        std::fs::write(out, png).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    }
    let json = if m.get_flag("compact") {
        // The writer emits UTF-8, so this takes the buffer as it is (no copy); the lossy path
        // only exists so that a writer bug cannot panic the CLI.
        graspd::database::database_json(&plan.database, &[]).map(|bytes| {
            String::from_utf8(bytes).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
        })
    } else {
        serde_json::to_string_pretty(&plan.database)
    }
    .map_err(|e| format!("cannot serialise the database: {e}"))?;
    print_stdout(&json)
}

/// The OpenAPI document as committed in `openapi/openapi.json`.
fn openapi_json() -> String {
    graspd::service::openapi()
        .to_pretty_json()
        .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

fn run_serve(m: &ArgMatches) -> Result<(), String> {
    use graspd::service::settings::{LogFormat, Settings};
    // Before any thread exists: the allocator's heaps are made per thread.
    let tuning = graspd::service::memory::tune_allocator();
    let flags: Vec<(&str, String)> = ["bind", "log_format", "log_filter"]
        .into_iter()
        .filter_map(|k| m.get_one::<String>(k).map(|v| (k, v.clone())))
        .collect();
    let config = m.get_one::<PathBuf>("config").map(PathBuf::as_path);
    let settings = Settings::load(config, std::env::vars(), &flags).map_err(|e| e.to_string())?;
    let filter = tracing_subscriber::EnvFilter::try_new(&settings.log_filter)
        .map_err(|e| format!("log_filter {:?}: {e}", settings.log_filter))?;
    let logs = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    match settings.log_format {
        LogFormat::Json => logs.json().flatten_event(true).init(),
        LogFormat::Text => logs.with_ansi(false).init(),
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| format!("cannot start the runtime: {e}"))?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(settings.bind)
            .await
            .map_err(|e| format!("cannot listen on {}: {e}", settings.bind))?;
        let addr = listener.local_addr().map_err(|e| e.to_string())?;
        tracing::info!(
            %addr,
            plan_slots = settings.concurrent_plans(),
            max_queued_plans = settings.max_queued_plans,
            api_keys = settings.api_keys.len(),
            malloc_arena_max = tuning.arena_max,
            malloc_mmap_threshold_bytes = tuning.mmap_threshold_bytes,
            malloc_trim_threshold_bytes = tuning.trim_threshold_bytes,
            "listening on http://{addr} (docs at http://{addr}/docs)"
        );
        graspd::service::serve_until(listener, settings, graspd::service::shutdown_signal())
            .await
            .map_err(|e| format!("server failed: {e}"))
    })
}

fn print_stdout(text: &str) -> Result<(), String> {
    let mut stdout = std::io::stdout().lock();
    match writeln!(stdout, "{text}") {
        // A closed pipe (`graspd plan x.png | head`) is the reader's choice, not a failure.
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(format!("cannot write to stdout: {e}")),
        _ => Ok(()),
    }
}
