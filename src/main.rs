//! The `wlr-studio` command line: `run`, `bench`, `gui`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use wlr_studio::{bench, headless, render, scenario::Scenario, telemetry};

const USAGE: &str = "\
wlr-studio: tune the whole-body controller of a two wheel-legged robot (Xin et al. 2019)

usage:
  wlr-studio [gui [SCENARIO.toml]] [--quit-after-s N] [--screenshot FILE.png] [--size WxH]
                                   [--report] [--rerun SINK]
        the window: the robot in 3D while it simulates in real time, sliders for every gain,
        live plots (default scenario: assets/scenarios/paper_velocity.toml). --quit-after-s
        closes it after N simulated seconds, with --screenshot writing the window to a PNG
        first; --report prints the median frame rate and real-time factor at exit
  wlr-studio run SCENARIO.toml [--set KEY=VALUE]... [--out DIR]
                 [--screenshot-at T1,T2,...] [--size WxH]
        run a scenario headless as fast as it goes; write DIR/trace.csv and
        DIR/metrics.json (DIR defaults to out/<scenario name>); with --screenshot-at,
        render DIR/frame_<t>.png at each time, off screen (default size 640x360)
        --rerun spawn | connect[=URL] | save=FILE.rrd   stream every trace to Rerun
        --rerun-every N                                   keep every N-th tick (default 1)
  wlr-studio bench [--json] [--runs N] [--render]
        simulation steps per second and controller time per tick (medians); with
        --render also the time to render and read back a 1280x720 frame off screen
  wlr-studio help

  --set KEY=VALUE   override a scenario key: a dotted key (ground.mu, gains.lambda,
                    duration_s) and a TOML value (0.3, false, '[{to_mps=3.0,over_s=2.0}]')
exit status: 0 done (a fall is reported in the metrics), 2 bad input, 1 run-time failure";

/// A command-line mistake: printed with the usage, exit status 2.
struct Usage(String);

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match dispatch(&args) {
        Ok(code) => code,
        Err(Usage(msg)) => {
            eprintln!("error: {msg}\n\n{USAGE}");
            ExitCode::from(2)
        }
    }
}

fn dispatch(args: &[String]) -> Result<ExitCode, Usage> {
    match args.first().map(String::as_str) {
        Some("run") => cmd_run(&args[1..]),
        Some("bench") => cmd_bench(&args[1..]),
        Some("gui") => cmd_gui(&args[1..]),
        None => cmd_gui(&[]),
        Some(a) if a.starts_with("--") && a != "--help" => cmd_gui(args),
        Some("help" | "--help" | "-h") => {
            println!("{USAGE}");
            Ok(ExitCode::SUCCESS)
        }
        Some(other) => Err(Usage(format!("unknown command `{other}`"))),
    }
}

fn value<'a>(args: &'a [String], i: &mut usize, flag: &str) -> Result<&'a str, Usage> {
    *i += 1;
    args.get(*i)
        .map(String::as_str)
        .ok_or_else(|| Usage(format!("{flag} needs a value")))
}

fn cmd_run(args: &[String]) -> Result<ExitCode, Usage> {
    let mut scenario_path: Option<PathBuf> = None;
    let mut sets = Vec::new();
    let mut out: Option<PathBuf> = None;
    let mut shots: Option<String> = None;
    let mut size = (640, 360);
    let mut rerun_sink: Option<telemetry::Sink> = None;
    let mut rerun_every = 1u64;
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--set" => sets.push(value(args, &mut i, "--set")?.to_string()),
            "--out" => out = Some(PathBuf::from(value(args, &mut i, "--out")?)),
            "--screenshot-at" => shots = Some(value(args, &mut i, "--screenshot-at")?.to_string()),
            "--size" => {
                size = headless::parse_size(value(args, &mut i, "--size")?).map_err(Usage)?
            }
            "--rerun" => {
                rerun_sink =
                    Some(telemetry::Sink::parse(value(args, &mut i, "--rerun")?).map_err(Usage)?)
            }
            "--rerun-every" => {
                let v = value(args, &mut i, "--rerun-every")?;
                rerun_every = v
                    .parse::<u64>()
                    .ok()
                    .filter(|n| (1..=1000).contains(n))
                    .ok_or_else(|| {
                        Usage(format!(
                            "--rerun-every: `{v}` is not a tick count in [1, 1000]"
                        ))
                    })?;
            }
            a if a.starts_with("--") => return Err(Usage(format!("unknown option `{a}`"))),
            a => {
                if scenario_path.is_some() {
                    return Err(Usage(format!("unexpected argument `{a}`")));
                }
                scenario_path = Some(PathBuf::from(a));
            }
        }
        i += 1;
    }
    let path = scenario_path.ok_or_else(|| Usage("run needs a SCENARIO.toml".into()))?;
    let scenario = match Scenario::load(&path, &sets) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let plan = match &shots {
        Some(arg) => Some(headless::ScreenshotPlan {
            times_s: headless::parse_times(arg, scenario.settings.duration_s).map_err(Usage)?,
            width: size.0,
            height: size.1,
        }),
        None => None,
    };
    match run_scenario(
        scenario,
        plan.as_ref(),
        out,
        rerun_sink.as_ref(),
        rerun_every,
    ) {
        Ok(true) => Ok(ExitCode::SUCCESS),
        Ok(false) => Ok(ExitCode::from(130)),
        Err(e) => {
            eprintln!("error: {e}");
            Ok(ExitCode::from(1))
        }
    }
}

/// The run after its input was checked: renderer first (no adapter fails before anything is
/// written), then the output folder, the Rerun stream, the run, and the files. Returns false
/// when Ctrl-C stopped it.
fn run_scenario(
    scenario: Scenario,
    plan: Option<&headless::ScreenshotPlan>,
    out: Option<PathBuf>,
    rerun_sink: Option<&telemetry::Sink>,
    rerun_every: u64,
) -> Result<bool, String> {
    let mut renderer = match plan {
        Some(p) => Some(render::Headless::new(p.width, p.height).map_err(|e| e.to_string())?),
        None => None,
    };
    let out = out.unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    headless::prepare_out_dir(&out).map_err(|e| e.to_string())?;
    let mut stream = match rerun_sink {
        Some(sink) => {
            let (t, warning) = telemetry::Telemetry::open(
                sink,
                &scenario.name,
                &scenario.description,
                &scenario.settings,
                rerun_every,
            )
            .map_err(|e| e.to_string())?;
            if let Some(w) = warning {
                eprintln!("warning: {w}");
            }
            t
        }
        None => telemetry::Telemetry::inactive(),
    };
    // Ctrl-C stops the run between ticks; the recording and the files are still finished
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed));
    }
    let (result, frames) = match (plan, renderer.as_mut()) {
        (Some(p), Some(r)) => {
            headless::simulate_with_screenshots(scenario, p, r, &stop, |_, rec| stream.record(rec))
            .map_err(|e| e.to_string())?
        }
        _ => (
            headless::simulate_until(scenario, &stop, |_, rec| stream.record(rec)),
            Vec::new(),
        ),
    };
    let m = &result.metrics;
    let csv = headless::trace_csv(&result.trace);
    let json = serde_json::to_string_pretty(m).map_err(|e| e.to_string())?;
    let mut files: Vec<(String, &[u8])> = vec![
        ("trace.csv".into(), csv.as_bytes()),
        ("metrics.json".into(), json.as_bytes()),
    ];
    for (t, png) in &frames {
        files.push((headless::frame_name(*t), png));
    }
    for (name, bytes) in files {
        headless::write_atomic(&out.join(&name), bytes).map_err(|e| e.to_string())?;
    }
    // the stream drains while the files above were written; now wait for it
    if !stream.finish(std::time::Duration::from_secs(10)) {
        eprintln!("warning: the Rerun stream did not finish within 10 s (viewer gone?)");
    }
    print!("{}", headless::summary(m));
    println!("wrote {}", out.display());
    if let Some(a) = &m.adapter {
        println!("rendered {} frames with {a}", frames.len());
    }
    if m.fell {
        eprintln!(
            "warning: {}",
            m.fault.as_deref().unwrap_or("the robot fell")
        );
    }
    if m.interrupted {
        eprintln!("interrupted: wrote what was simulated");
    }
    Ok(!m.interrupted)
}

const DEFAULT_SCENARIO: &str = "assets/scenarios/paper_velocity.toml";

fn cmd_gui(args: &[String]) -> Result<ExitCode, Usage> {
    let mut path: Option<String> = None;
    let mut options = wlr_studio::app::GuiOptions::default();
    let mut size = (1280.0f32, 720.0f32);
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--quit-after-s" => {
                let v = value(args, &mut i, "--quit-after-s")?;
                let t: f64 = v
                    .parse()
                    .ok()
                    .filter(|t: &f64| t.is_finite() && *t > 0.0 && *t <= 3600.0)
                    .ok_or_else(|| {
                        Usage(format!(
                            "--quit-after-s: `{v}` is not a time in (0, 3600] s"
                        ))
                    })?;
                options.quit_after_s = Some(t);
            }
            "--screenshot" => {
                options.screenshot = Some(PathBuf::from(value(args, &mut i, "--screenshot")?))
            }
            "--size" => {
                let (w, h) = headless::parse_size(value(args, &mut i, "--size")?).map_err(Usage)?;
                size = (w as f32, h as f32);
            }
            "--report" => options.report = true,
            "--rerun" => {
                options.rerun =
                    Some(telemetry::Sink::parse(value(args, &mut i, "--rerun")?).map_err(Usage)?)
            }
            a if a.starts_with("--") => return Err(Usage(format!("unknown option `{a}`"))),
            a => {
                if path.is_some() {
                    return Err(Usage(format!("unexpected argument `{a}`")));
                }
                path = Some(a.to_string());
            }
        }
        i += 1;
    }
    let path = path.unwrap_or_else(|| DEFAULT_SCENARIO.to_string());
    let scenario = match Scenario::load(std::path::Path::new(&path), &[]) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    if options.screenshot.is_some() && options.quit_after_s.is_none() {
        return Err(Usage("--screenshot needs --quit-after-s".into()));
    }
    match wlr_studio::app::run(scenario, &path, options, size) {
        Ok(0) => Ok(ExitCode::SUCCESS),
        Ok(c) => Ok(ExitCode::from(c as u8)),
        Err(e) => {
            eprintln!("error: {e}");
            Ok(ExitCode::from(1))
        }
    }
}

fn cmd_bench(args: &[String]) -> Result<ExitCode, Usage> {
    let mut json = false;
    let mut with_render = false;
    let mut runs = 7;
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--json" => json = true,
            "--render" => with_render = true,
            "--runs" => {
                let v = value(args, &mut i, "--runs")?;
                runs = v
                    .parse::<usize>()
                    .ok()
                    .filter(|n| (1..=1000).contains(n))
                    .ok_or_else(|| Usage(format!("--runs: `{v}` is not a count in [1, 1000]")))?;
            }
            a => return Err(Usage(format!("unknown option `{a}`"))),
        }
        i += 1;
    }
    let r = bench::run(runs);
    let rendered = if with_render {
        match bench::render(1280, 720, runs.max(5)) {
            Ok(x) => Some(x),
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(ExitCode::from(1));
            }
        }
    } else {
        None
    };
    if json {
        let mut v = serde_json::json!({
            "steps_per_s": r.steps_per_s,
            "controller_tick_ns": r.controller_tick_ns,
            "steps_per_s_min": r.steps_per_s_min,
            "steps_per_s_max": r.steps_per_s_max,
            "runs": r.runs,
            "steps_per_run": r.steps_per_run,
        });
        if let Some((ms, adapter)) = &rendered {
            v["render_1280x720_ms"] = serde_json::json!(ms);
            v["adapter"] = serde_json::to_value(adapter).unwrap_or_default();
        }
        println!("{v}");
    } else {
        println!(
            "simulation with controller: {:.0} steps/s (median of {} runs of {} steps; min {:.0}, max {:.0})",
            r.steps_per_s, r.runs, r.steps_per_run, r.steps_per_s_min, r.steps_per_s_max
        );
        println!(
            "controller alone: {:.0} ns per tick (median)",
            r.controller_tick_ns
        );
        if let Some((ms, a)) = &rendered {
            println!(
                "render and read back 1280x720: {ms:.1} ms (median; {} via {}, {})",
                a.name, a.backend, a.device_type
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
