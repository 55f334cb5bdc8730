//! The `wlr-studio` command line: `run`, `sweep`, `tune`, `report`, `bench`, `gui` (parsed by
//! clap). Errors are reported once, here, with their exit status: 0 done, 2 bad input, 1
//! run-time failure, 130 interrupted.

use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use wlr_studio::scenario::{Scenario, ScenarioError};
use wlr_studio::session::{Session, TickRecord};
use wlr_studio::{app, bench, headless, output, render, telemetry};

/// `println!` that ends the process quietly, with the status a shell gives a SIGPIPE (141),
/// when standard output is closed (`wlr-studio bench | head -1`), instead of panicking. The
/// signal itself stays ignored (Rust's default), so that a Rerun viewer going away in
/// mid-stream is an error the stream reports and survives, not a kill.
macro_rules! out {
    ($($arg:tt)*) => {
        write_stdout(&format!("{}\n", format_args!($($arg)*)))
    };
}

/// Writes `text` to standard output as [`out!`] does.
fn write_stdout(text: &str) {
    use std::io::Write as _;
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        stdout_failed(e);
    }
}

fn stdout_failed(e: std::io::Error) -> ! {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(141);
    }
    eprintln!("error: cannot write to standard output: {e}");
    std::process::exit(1);
}

const DEFAULT_SCENARIO: &str = "assets/scenarios/paper_velocity.toml";

const EXIT_STATUS: &str = "Exit status: 0 done (a fall is reported in the metrics), 2 bad input \
(nothing written),\n1 run-time failure, 130 interrupted (Ctrl-C; what was simulated is written)";

/// Tune the whole-body controller of a two wheel-legged robot (Xin et al. 2019).
///
/// With no command, or with only the window's options (`wlr-studio --quit-after-s 2`),
/// opens the window on assets/scenarios/paper_velocity.toml, as `gui` does.
#[derive(Parser)]
#[command(
    name = "wlr-studio",
    version,
    verbatim_doc_comment,
    after_help = EXIT_STATUS,
    args_conflicts_with_subcommands = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    window: WindowOptions,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario headless as fast as it goes; write DIR/trace.csv and DIR/metrics.json
    ///
    /// trace.csv holds one row per control tick. With --screenshot-at, also renders
    /// DIR/frame_<t>.png at each time, off screen (no display needed); with --rerun,
    /// streams every trace to Rerun.
    #[command(after_help = EXIT_STATUS, verbatim_doc_comment)]
    Run(RunArgs),
    /// Sweep one to three parameters over a grid (or Latin-hypercube samples), every run on
    /// every core; write DIR/sweep.csv and, for a grid, maps (DIR/map_<metric>.png)
    ///
    /// Each run is a headless run of SCENARIO with the values applied (by the registry's
    /// rules) after --preset and --set. sweep.csv has one row per run: `run`, the values, then
    /// every metric of metrics.json (`fell` marks falls). A rerun into the same DIR skips the
    /// rows already there; Ctrl-C leaves the finished rows. The maps are drawn for a grid: a
    /// heat map per metric for two parameters (falls crossed), the metric against the
    /// parameter for one, and for three a heat map of the last two per value of the first
    /// (DIR/map_<metric>_<first id>_<value>.png).
    #[command(after_help = EXIT_STATUS, verbatim_doc_comment)]
    Sweep(SweepArgs),
    /// Simulation steps per second and controller time per tick (medians).
    ///
    /// With --render also the time to render and read back a 1280x720 frame off screen.
    Bench(BenchArgs),
    /// Tune preset parameters by CMA-ES on one or more scenarios; write DIR/best.toml,
    /// DIR/history.csv and DIR/convergence.png
    ///
    /// Searches the --params in log scale within their registry ranges, starting from the
    /// first scenario's values after --set. Each candidate runs every scenario; its cost is
    /// the sum of --cost over them. best.toml is a preset (`run SCENARIO --preset
    /// DIR/best.toml`, the window's "load preset").
    #[command(after_help = EXIT_STATUS, verbatim_doc_comment)]
    Tune(TuneArgs),
    /// The window's simulation loop for hours of simulated time under random actions;
    /// print its reliability figures
    ///
    /// The live runner driven through its own command path (no drawing, no clock), a random
    /// action every 0.5 s simulated: a registry value anywhere in its allowed range, pushes,
    /// drags, friction patches, mu ramps, speed plans, resets, preset loads, scenario
    /// switches, seeded. Prints the panics (goal 0), faults shown and recovered, resident
    /// memory after the warm-up and at the end (goal: within 5 MB), the slowest tick and the
    /// count of each action. Exit status 1 when a goal is missed.
    #[command(verbatim_doc_comment)]
    Soak(SoakArgs),
    /// Run a list of run specifications (one JSON line each); write one JSON line of metrics
    /// per run
    ///
    /// The tasks are what `sweep --emit-tasks` and `tune --emit-tasks` write (a scenario file,
    /// its preset and --set overrides, the run's registry values): what any engine (Ray, Slurm,
    /// a shell loop) calls on its share. Results go to stdout as runs finish, or with --out to
    /// DIR/results.jsonl, sorted by run; `sweep --results` reads them. A task that cannot be
    /// run is a result line with its error, not a failure of the batch. See docs/ray.md.
    #[command(name = "run-batch", after_help = EXIT_STATUS, verbatim_doc_comment)]
    RunBatch(RunBatchArgs),
    /// The window: the robot in 3D while it simulates in real time, sliders for every gain,
    /// live plots.
    Gui(GuiArgs),
    /// The paper's two scenarios against the paper's figures, as one self-contained HTML page
    ///
    /// Runs paper_velocity (A) and paper_ice (B), again with --preset when given, and writes
    /// DIR/report.html: tables of the paper's figures against ours with pass or fail, plots,
    /// the departures from the paper, the machine and versions.
    #[command(after_help = EXIT_STATUS, verbatim_doc_comment)]
    Report(ReportArgs),
    /// Read a URDF as the paper's robot and print what was understood
    ///
    /// Merged bodies (name, mass, CoM), the joint roles and how each file angle maps to the
    /// paper's, the motors' limits, the model's parameters (m_b, I_by, L1, L2, r, z_1, the
    /// links' masses and CoMs), the total mass and the rest pose. Roles come from the joint
    /// names or the tree's shape, or --joint; a joint that is none of the six must be locked.
    #[command(after_help = EXIT_STATUS, verbatim_doc_comment)]
    Robot(RobotArgs),
    /// Write a ready scenario for a URDF: the robot standing, driving a plan its wheels can
    /// follow, with gains carried over from the defaults
    ///
    /// The scenario names the URDF (relative to itself), its joint roles, locked joints and
    /// package paths, a nominal height (hips 0.8 (L1 + L2) above the axles), a speed plan (half
    /// the wheels' top speed, a quarter of the acceleration their torque gives, at most the
    /// paper's 5 m/s and 2.5 m/s^2, ramps at least the paper's 3 s; --peak-mps to choose) and
    /// each mass-dependent gain as the default times this robot's plant over the paper robot's
    /// (m_b, I_by, I_bx or I_z), which keeps each loop's bandwidth and damping ratio (the roll
    /// stiffness also at least its ratio to gravity's). It is loaded as `run` reads it before
    /// it is written; an existing file is kept unless --force.
    #[command(after_help = EXIT_STATUS, verbatim_doc_comment)]
    Init(InitArgs),
}

#[derive(Args)]
struct InitArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// The scenario to write; its folder must exist.
    #[arg(long, value_name = "SCENARIO.toml")]
    out: PathBuf,
    /// The plan's peak speed (m/s), within 0.8 of the wheels' top speed.
    #[arg(long, value_name = "MPS")]
    peak_mps: Option<f64>,
    /// Replace SCENARIO.toml if it exists.
    #[arg(long)]
    force: bool,
}

#[derive(Args)]
struct RobotArgs {
    /// The robot description.
    #[arg(value_name = "URDF")]
    urdf: PathBuf,
    /// A joint's role (repeatable): ROLE one of left_hip, left_knee, left_wheel, right_hip,
    /// right_knee, right_wheel.
    #[arg(long = "joint", value_name = "ROLE=NAME", value_parser = joint_role)]
    joints: Vec<(wlr_studio::model::roles::Role, String)>,
    /// A joint held at an angle (rad) and merged as a fixed one (repeatable): a hip abduction
    /// or yaw joint, which the paper's planar leg does not have.
    #[arg(long = "lock", value_name = "NAME=RAD", value_parser = locked_joint)]
    locks: Vec<(String, f64)>,
    /// A folder holding ROS packages (repeatable): `package://NAME/x` is DIR/NAME/x.
    #[arg(long = "package-path", value_name = "DIR")]
    package_paths: Vec<PathBuf>,
}

fn joint_role(s: &str) -> Result<(wlr_studio::model::roles::Role, String), String> {
    let (role, name) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected ROLE=NAME"))?;
    Ok((
        wlr_studio::model::roles::Role::parse(role)?,
        name.to_string(),
    ))
}

fn locked_joint(s: &str) -> Result<(String, f64), String> {
    let (name, q) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected NAME=RAD"))?;
    let q: f64 = q
        .parse()
        .map_err(|_| format!("`{q}` is not a number (an angle in rad)"))?;
    if !q.is_finite() {
        return Err(format!("{name}={q}: the angle must be finite"));
    }
    Ok((name.to_string(), q))
}

impl RobotArgs {
    fn options(self) -> (PathBuf, wlr_studio::model::import::ImportOptions) {
        let options = wlr_studio::model::import::ImportOptions {
            joints: self.joints.into_iter().collect(),
            locked: self.locks.into_iter().collect(),
            package_paths: self.package_paths,
        };
        (self.urdf, options)
    }
}

fn cmd_robot(a: RobotArgs) -> anyhow::Result<ExitCode> {
    let (urdf, options) = a.options();
    let imported =
        wlr_studio::model::import::import_file(&urdf, &options).map_err(BadInput::from)?;
    print!("{}", wlr_studio::model::summary::summary(&imported));
    Ok(ExitCode::SUCCESS)
}

fn cmd_init(a: InitArgs) -> anyhow::Result<ExitCode> {
    use wlr_studio::init::{init, InitError, InitRequest};
    let (urdf, import) = a.robot.options();
    let request = InitRequest {
        urdf,
        out: a.out,
        import,
        peak_mps: a.peak_mps,
        force: a.force,
    };
    match init(&request) {
        Ok(said) => {
            println!("{said}");
            Ok(ExitCode::SUCCESS)
        }
        Err(InitError::Robot(e)) => Err(BadInput::from(e).into()),
        Err(e @ (InitError::Refused(_) | InitError::Check(_))) => {
            Err(BadInput::Value(e.to_string()).into())
        }
        Err(e) => Err(e.into()),
    }
}

#[derive(Args)]
struct ReportArgs {
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "out/report")]
    out: PathBuf,
    /// A tuned gain preset to run both scenarios with as well (a column of its own).
    #[arg(long, value_name = "FILE.toml")]
    preset: Option<PathBuf>,
}

#[derive(Args)]
struct RunArgs {
    /// The scenario file.
    #[arg(value_name = "SCENARIO.toml")]
    scenario: PathBuf,
    /// Override a scenario key (repeatable)
    ///
    /// KEY is dotted (ground.mu, gains.lambda, duration_s), VALUE is TOML
    /// (0.3, false, '[{to_mps=3.0,over_s=2.0}]'), e.g. --set ground.mu=0.3
    #[arg(long = "set", value_name = "KEY=VALUE", verbatim_doc_comment)]
    sets: Vec<String>,
    /// Apply a gain preset (its [gains] and [slip] tables) over the scenario's values;
    /// --set still wins.
    #[arg(long, value_name = "FILE.toml")]
    preset: Option<PathBuf>,
    /// Output folder [default: out/<scenario name>].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Render DIR/frame_<t>.png at these simulation times in s, each in [0, duration_s].
    #[arg(long, value_name = "T1,T2,...", value_parser = screenshot_times)]
    screenshot_at: Option<String>,
    /// Screenshot size in pixels, each in [16, 4096].
    #[arg(long, value_name = "WxH", default_value = "640x360", value_parser = size)]
    size: (u32, u32),
    /// Stream every trace to Rerun: spawn | connect[=URL] | save=FILE.rrd.
    #[arg(long, value_name = "SINK", value_parser = sink)]
    rerun: Option<telemetry::Sink>,
    /// Keep every N-th tick in the Rerun stream, N in [1, 1000].
    #[arg(long, value_name = "N", default_value_t = 1,
          value_parser = clap::value_parser!(u64).range(1..=1000))]
    rerun_every: u64,
    /// A/B: run A = the scenario with this gain preset beside B = the scenario, from the same
    /// start, in lockstep; writes DIR/a/ and DIR/b/ (each a run's files), the frames with A as
    /// a ghost, and the score of A against B; with --rerun both robots are streamed, under
    /// ab/a/ and ab/b/, on the same plots.
    #[arg(long, value_name = "PRESET.toml")]
    ab: Option<PathBuf>,
    /// With --ab: A's ghost beside B rather than over it, in the frames of --screenshot-at and the
    /// Rerun stream's 3D view.
    #[arg(long, requires = "ab")]
    ghost_beside: bool,
}

#[derive(Args)]
struct SweepArgs {
    /// The scenario file.
    #[arg(value_name = "SCENARIO.toml")]
    scenario: PathBuf,
    /// A swept parameter: its registry id, range and number of values (repeatable, one to
    /// three), e.g. --param gains.lambda=20..200:12; with --random leave `:N` out.
    #[arg(long = "param", value_name = "ID=LO..HI:N", required = true)]
    params: Vec<String>,
    /// Space this parameter's values geometrically (LO > 0), e.g. --log gains.boundary_layer.
    #[arg(long = "log", value_name = "ID")]
    logs: Vec<String>,
    /// N Latin-hypercube samples of the ranges instead of a grid, N in [1, 100000].
    #[arg(long, value_name = "N",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100_000))]
    random: Option<usize>,
    /// The seed of --random.
    #[arg(long, value_name = "S", default_value_t = 0)]
    seed: u64,
    /// Override a scenario key for every run (repeatable), as `run --set`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Apply a gain preset to every run before --set.
    #[arg(long, value_name = "FILE.toml")]
    preset: Option<PathBuf>,
    /// The metrics to map, comma-separated [default: speed_error_max_abs_mps,
    /// chatter_torque_tv_nm_per_s, s_outside_boundary_frac].
    #[arg(long, value_name = "METRIC,...", value_delimiter = ',')]
    maps: Option<Vec<String>>,
    /// Worker threads, N in [1, 256] [default: every core].
    #[arg(long, value_name = "N",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=256))]
    threads: Option<usize>,
    /// Also write each run's trace.csv and metrics.json to DIR/runs/<run>/.
    #[arg(long)]
    traces: bool,
    /// Take the runs these results files hold (`run-batch` output for this sweep's
    /// --emit-tasks) as done, then run the rest (repeatable).
    #[arg(long = "results", value_name = "FILE.jsonl")]
    results: Vec<PathBuf>,
    #[command(flatten)]
    backend: BackendArgs,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

#[derive(Args)]
struct TuneArgs {
    /// The scenario files (the first one's values are the start point).
    #[arg(value_name = "SCENARIO.toml", required = true)]
    scenarios: Vec<PathBuf>,
    /// The preset parameters to search, comma-separated (gains.lambda,gains.kp_z).
    #[arg(long, value_name = "ID,ID,...")]
    params: String,
    /// Override a scenario key in every scenario (repeatable), as for `run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// The cost of one run, over its metrics (a candidate's: the sum over the scenarios).
    ///
    /// Numbers, metric names (metrics.json's, nested ones dotted), + - * / ( ), unary
    /// minus, max(a, b, ...), min(a, b, ...), abs(a); a flag is 0 or 1, a metric with no
    /// value NaN (the run then costs 10000). The default is explained in docs/reference.md.
    #[arg(long, value_name = "EXPR", verbatim_doc_comment,
          default_value = wlr_studio::workbench::cost::DEFAULT_COST)]
    cost: String,
    /// Candidate evaluations in all (each runs every scenario), N in [1, 1000000].
    #[arg(long, value_name = "N", default_value_t = 200,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1_000_000))]
    budget: usize,
    /// The optimiser's seed: the same seed gives the same files.
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Worker threads, N in [1, 256] [default: every core].
    #[arg(long, value_name = "N",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=256))]
    threads: Option<usize>,
    #[command(flatten)]
    backend: BackendArgs,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// Where a sweep's or a tune's runs execute, and their tasks.
#[derive(Args)]
struct BackendArgs {
    /// Where the runs execute: `local` (this machine's threads) or `ray[=HOST:PORT]` (the Ray
    /// cluster whose head listens there; `ray` alone starts a local one). See docs/ray.md.
    #[arg(long, value_name = "local|ray[=ADDRESS]", default_value = "local")]
    backend: String,
    /// With --backend ray: runs per Ray task, N in [1, 10000].
    #[arg(long = "ray-batch", value_name = "N", default_value_t = 25,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=10_000))]
    ray_batch: usize,
    /// With --backend ray: retries of a Ray task that failed (a crash, a lost node), N in
    /// [0, 100]; then its runs are retried alone, and one that still fails is a failed row.
    #[arg(long = "ray-retries", value_name = "N", default_value_t = 3,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(0..=100))]
    ray_retries: usize,
    /// With --backend ray: the Python that has `ray` [default: $WLR_RAY_PYTHON, else
    /// ~/.cache/wlr-studio/ray-venv/bin/python, else python3].
    #[arg(long = "ray-python", value_name = "PYTHON")]
    ray_python: Option<PathBuf>,
    /// With --backend ray: the wlr-studio binary's path on the cluster's nodes [default:
    /// this binary's path].
    #[arg(long = "ray-binary", value_name = "PATH")]
    ray_binary: Option<PathBuf>,
    /// Write the runs' tasks (one JSON line each, for `run-batch`) to FILE: `sweep` writes
    /// those not done yet and exits without running; `tune` appends each generation's as it
    /// sends them.
    #[arg(long = "emit-tasks", value_name = "FILE")]
    emit_tasks: Option<PathBuf>,
}

#[derive(Args)]
struct SoakArgs {
    /// Simulated hours, H in (0, 100].
    #[arg(long = "sim-hours", value_name = "H", default_value_t = 1.0)]
    sim_hours: f64,
    /// The random actions' seed: the same seed, the same actions.
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// The folder with scenarios/ and presets/ to switch between and load.
    #[arg(long, value_name = "DIR", default_value = "assets")]
    assets: PathBuf,
}

#[derive(Args)]
struct RunBatchArgs {
    /// The tasks file (`-`: standard input).
    #[arg(value_name = "TASKS.jsonl")]
    tasks: PathBuf,
    /// Run only the task on this line (0-based, blank lines not counted): one run per job of
    /// an array (Slurm's $SLURM_ARRAY_TASK_ID).
    #[arg(long, value_name = "I")]
    index: Option<usize>,
    /// Write DIR/results.jsonl (DIR/results-I.jsonl with --index), sorted by run, instead of
    /// standard output.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Worker threads, N in [1, 256] [default: every core].
    #[arg(long, value_name = "N",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=256))]
    threads: Option<usize>,
}

#[derive(Args)]
struct BenchArgs {
    /// Print one JSON line (steps_per_s, controller_tick_ns, ...).
    #[arg(long)]
    json: bool,
    /// Number of runs (medians are reported), N in [1, 1000].
    #[arg(long, value_name = "N", default_value_t = 7,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
    runs: usize,
    /// Also time rendering and reading back a 1280x720 frame off screen.
    #[arg(long)]
    render: bool,
    /// Instead: the sweep's throughput, runs per second on one thread and on --threads
    /// (alternated batches of full paper_velocity runs, medians of --runs pairs), and the ratio,
    /// beside the machine's own scaling (a pure-compute kernel timed in the same pairs).
    #[arg(long)]
    sweep: bool,
    /// The threads of --sweep, N in [1, 256] [default: every core].
    #[arg(long, value_name = "N", requires = "sweep",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=256))]
    threads: Option<usize>,
    /// Override a key of the benchmark's scenario (repeatable), as `run --set`: a lever
    /// timed, e.g. `--set sim.solver_iterations=3`. A timed run that falls is an error.
    #[arg(long = "set", value_name = "KEY=VALUE", conflicts_with = "sweep")]
    sets: Vec<String>,
}

#[derive(Args)]
struct GuiArgs {
    /// The scenario file.
    #[arg(value_name = "SCENARIO.toml", default_value = DEFAULT_SCENARIO)]
    scenario: String,
    #[command(flatten)]
    window: WindowOptions,
}

#[derive(Args)]
#[command(next_help_heading = "Window options")]
struct WindowOptions {
    /// Close the window after S simulated seconds, S in (0, 3600].
    #[arg(long, value_name = "S", value_parser = quit_time_s)]
    quit_after_s: Option<f64>,
    /// Before closing, write the window to this PNG (needs --quit-after-s).
    #[arg(long, value_name = "FILE.png", requires = "quit_after_s")]
    screenshot: Option<PathBuf>,
    /// Window size in pixels, each in [16, 4096].
    #[arg(long, value_name = "WxH", default_value = "1280x720", value_parser = size)]
    size: (u32, u32),
    /// Print the median frame rate and real-time factor at exit.
    #[arg(long)]
    report: bool,
    /// Stream to Rerun: spawn | connect[=URL] | save=FILE.rrd.
    #[arg(long, value_name = "SINK", value_parser = sink)]
    rerun: Option<telemetry::Sink>,
    /// Leave parts of the window out, comma-separated: the 3D view, the plots (a slow
    /// machine; `scripts/bench-window.sh` times the frame with each left out).
    #[arg(long, value_name = "PART,...", value_delimiter = ',')]
    hide: Vec<HidePart>,
    /// Start from the scenario alone: the last used values (restored by default, the status
    /// bar names their file) are not applied.
    #[arg(long)]
    fresh: bool,
    /// Start with A pinned: A = the scenario with this gain preset, B = the scenario (the
    /// window's "pin A" then the sliders back; `scripts/bench-window.sh` times it).
    #[arg(long, value_name = "PRESET.toml")]
    ab: Option<PathBuf>,
    /// Start a tune in the background with the window, as its tune panel does: CMA-ES over
    /// these preset parameters (comma-separated) on the scenario with the window's values
    /// (`scripts/bench-window.sh` times the window meanwhile).
    #[arg(long, value_name = "ID,ID,...")]
    tune: Option<String>,
    /// The window's tune's evaluations, N in [1, 100000].
    #[arg(long, value_name = "N", default_value_t = 60,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100_000))]
    tune_budget: usize,
    /// Close the window (with its screenshot) as soon as the tune of --tune has ended, or at
    /// --quit-after-s if that comes first.
    #[arg(long, requires_all = ["tune", "quit_after_s"])]
    quit_after_tune: bool,
    /// Where the window's tunes write [default: out/window-tune].
    #[arg(long, value_name = "DIR")]
    tune_out: Option<PathBuf>,
    /// Draw the robot's meshes at the file's full detail: no coarser levels where their
    /// triangles are smaller than a pixel (`scripts/bench-window.sh` times both).
    #[arg(long)]
    full_detail: bool,
}

/// A part of the window `gui --hide` leaves out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum HidePart {
    #[value(name = "3d")]
    View3d,
    Plots,
}

/// Input that passed the parser but not the checks that need the scenario: exit status 2.
#[derive(Debug, thiserror::Error)]
enum BadInput {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Preset(#[from] wlr_studio::presets::PresetError),
    #[error(transparent)]
    Sweep(#[from] wlr_studio::workbench::sweep::SweepError),
    #[error(transparent)]
    Base(#[from] wlr_studio::workbench::tasks::BaseError),
    #[error(transparent)]
    Robot(#[from] wlr_studio::model::description::DescriptionError),
    #[error("{0}")]
    Value(String),
}

fn main() -> ExitCode {
    let cli = Cli::parse(); // usage errors exit 2, --help 0
    let result = match cli.command {
        Some(Command::Run(a)) => cmd_run(a),
        Some(Command::Sweep(a)) => cmd_sweep(a),
        Some(Command::Bench(a)) => cmd_bench(a),
        Some(Command::Tune(a)) => cmd_tune(a),
        Some(Command::RunBatch(a)) => cmd_run_batch(a),
        Some(Command::Soak(a)) => cmd_soak(a),
        Some(Command::Gui(a)) => cmd_gui(a.scenario, a.window),
        Some(Command::Report(a)) => cmd_report(a),
        Some(Command::Robot(a)) => cmd_robot(a),
        Some(Command::Init(a)) => cmd_init(a),
        None => cmd_gui(DEFAULT_SCENARIO.to_string(), cli.window),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", message(&e));
            ExitCode::from(if e.is::<BadInput>() { 2 } else { 1 })
        }
    }
}

/// The error and its causes, each cause left out when a message before it already says it.
fn message(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain().map(|c| c.to_string()) {
        if !msg.contains(&cause) {
            if !msg.is_empty() {
                msg.push_str(": ");
            }
            msg.push_str(&cause);
        }
    }
    msg
}

/// A library message without its leading `FLAG: `, which clap's error already names.
fn without_flag(msg: String, flag: &str) -> String {
    match msg.strip_prefix(flag).and_then(|m| m.strip_prefix(": ")) {
        Some(rest) => rest.to_string(),
        None => msg,
    }
}

/// Parses `--size WxH` (each in [16, 4096]).
fn parse_size(arg: &str) -> Result<(u32, u32), String> {
    let bad =
        || format!("--size: `{arg}` is not WIDTHxHEIGHT with each in [16, 4096], e.g. 640x360");
    let (w, h) = arg.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(16..=4096).contains(&w) || !(16..=4096).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// Parses `--screenshot-at T1,T2,...` against the run's duration: sorted, without repeats.
fn parse_times(arg: &str, duration_s: f64) -> Result<Vec<f64>, String> {
    let mut times = Vec::new();
    for part in arg.split(',') {
        let t: f64 = part
            .trim()
            .parse()
            .map_err(|_| format!("--screenshot-at: `{part}` is not a time in seconds"))?;
        if !(t.is_finite() && (0.0..=duration_s).contains(&t)) {
            return Err(format!(
                "--screenshot-at: {t} is out of range: allowed [0, duration_s] = [0, {duration_s}]"
            ));
        }
        times.push(t);
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    times.dedup();
    Ok(times)
}

fn size(arg: &str) -> Result<(u32, u32), String> {
    parse_size(arg).map_err(|e| without_flag(e, "--size"))
}

fn sink(arg: &str) -> Result<telemetry::Sink, String> {
    telemetry::Sink::parse(arg).map_err(|e| without_flag(e, "--rerun"))
}

fn quit_time_s(arg: &str) -> Result<f64, String> {
    arg.parse::<f64>()
        .ok()
        .filter(|t| *t > 0.0 && *t <= 3600.0)
        .ok_or_else(|| format!("`{arg}` is not a time in (0, 3600] s"))
}

/// Checks the times' syntax; their range needs the scenario's duration and is checked after
/// it is loaded.
fn screenshot_times(arg: &str) -> Result<String, String> {
    parse_times(arg, f64::INFINITY)
        .map(|_| arg.to_string())
        .map_err(|e| without_flag(e, "--screenshot-at"))
}

/// A scenario with a preset's values (as `--set`s, before the user's own) and the `--set`s.
fn load_scenario(
    path: &Path,
    preset: Option<&Path>,
    user_sets: &[String],
) -> anyhow::Result<Scenario> {
    Ok(wlr_studio::workbench::tasks::load_base(path, preset, user_sets).map_err(BadInput::from)?)
}

/// Ctrl-C sets the returned flag (runs stop between ticks and write what they did).
fn stop_on_ctrl_c(what: &str) -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    if let Err(e) = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed)) {
        eprintln!("warning: Ctrl-C will end the {what} without writing its files: {e}");
    }
    stop
}

fn cmd_sweep(a: SweepArgs) -> anyhow::Result<ExitCode> {
    use wlr_studio::workbench::{self, sweep, tasks};
    let spec = tasks::BaseSpec::new(&a.scenario, a.preset.as_deref(), &a.sets);
    let base = spec.load().map_err(BadInput::from)?;
    let plan = sweep_plan(&a)?;
    let maps = match &a.maps {
        Some(names) => sweep::parse_maps(names).map_err(BadInput::from)?,
        None => sweep::DEFAULT_MAPS.to_vec(),
    };
    let runs = plan.points.len();
    let mut prepared =
        sweep::Sweep::prepare(&base, spec, plan, maps, &a.out).map_err(BadInput::from)?;
    if !a.results.is_empty() {
        let results = tasks::read_results(&a.results).map_err(BadInput::Value)?;
        let n = prepared.import(results);
        eprintln!("sweep: {n} runs taken from --results");
    }
    if let Some(path) = &a.backend.emit_tasks {
        let t = prepared.tasks(a.traces);
        output::write_atomic(path, tasks::tasks_text(&t).as_bytes())?;
        out!(
            "wrote {} tasks (of {runs} runs) to {}",
            t.len(),
            path.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let threads = a.threads.unwrap_or_else(workbench::available_threads);
    let mut backend = connect_backend(&a.backend, threads)?;
    eprintln!(
        "sweep: {runs} runs of {} on {} ({} already in {})",
        base.name,
        backend.describe(),
        prepared.already_done(),
        a.out.join("sweep.csv").display()
    );
    let stop = stop_on_ctrl_c("sweep");
    let started = std::time::Instant::now();
    let o = prepared.run(&mut backend, a.traces, &stop)?;
    let wall_s = started.elapsed().as_secs_f64();
    out!(
        "{} runs in {wall_s:.1} s ({:.2} runs/s), {} skipped (already done), {} fell, {} failed",
        o.runs,
        o.runs as f64 / wall_s.max(1e-9),
        o.skipped,
        o.fell,
        o.failed
    );
    out!("wrote {}", o.csv.display());
    for m in &o.maps {
        out!("wrote {}", m.display());
    }
    if o.interrupted {
        eprintln!("interrupted: sweep.csv holds the finished rows; rerun to go on");
        return Ok(ExitCode::from(130));
    }
    if o.failed > 0 {
        eprintln!(
            "error: {} runs could not be run: their rows' `fault` says why; a rerun into the \
             same --out runs them again",
            o.failed
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// The sweep's plan: `--param` ranges (`--log` ones geometric), a grid or `--random` samples.
fn sweep_plan(a: &SweepArgs) -> anyhow::Result<wlr_studio::workbench::sweep::SweepPlan> {
    use wlr_studio::workbench::sweep;
    let mut ranges = a
        .params
        .iter()
        .map(|p| sweep::parse_range(p))
        .collect::<Result<Vec<_>, _>>()
        .map_err(BadInput::from)?;
    for id in &a.logs {
        let r = ranges
            .iter_mut()
            .find(|r| r.id.param().id == id.trim())
            .ok_or_else(|| BadInput::Value(format!("--log {id}: not one of the --param ids")))?;
        r.log = true;
    }
    Ok(match a.random {
        Some(n) => sweep::SweepPlan::latin_hypercube(ranges, n, a.seed),
        None => sweep::SweepPlan::grid(ranges),
    }
    .map_err(BadInput::from)?)
}

/// The backend `--backend` names, connected before any run (no cluster there: exit 2).
fn connect_backend(
    a: &BackendArgs,
    threads: usize,
) -> anyhow::Result<wlr_studio::workbench::backend::Backend> {
    use wlr_studio::workbench::backend::{Backend, BackendError, RaySettings};
    let python = a.ray_python.clone().unwrap_or_else(|| {
        if let Some(p) = std::env::var_os("WLR_RAY_PYTHON") {
            return PathBuf::from(p);
        }
        let venv = std::env::var_os("HOME")
            .map(|h| PathBuf::from(h).join(".cache/wlr-studio/ray-venv/bin/python"));
        venv.filter(|p| p.exists())
            .unwrap_or_else(|| PathBuf::from("python3"))
    });
    let binary = match &a.ray_binary {
        Some(b) => b.clone(),
        None => std::env::current_exe()?,
    };
    Backend::connect(&a.backend, threads, |address| RaySettings {
        address,
        python,
        driver: None,
        binary,
        batch: a.ray_batch,
        retries: a.ray_retries,
    })
    .map_err(|e| match e {
        BackendError::Spec(_) | BackendError::Connect(_) => BadInput::Value(e.to_string()).into(),
        other => other.into(),
    })
}

fn cmd_soak(a: SoakArgs) -> anyhow::Result<ExitCode> {
    use wlr_studio::soak;
    if !(a.sim_hours > 0.0 && a.sim_hours <= 100.0) {
        return Err(
            BadInput::Value(format!("--sim-hours {}: allowed (0, 100]", a.sim_hours)).into(),
        );
    }
    let inputs = soak::SoakInputs::shipped(&a.assets).map_err(BadInput::Value)?;
    let sim_s = a.sim_hours * 3600.0;
    eprintln!(
        "soak: {:.2} h simulated, seed {}, {} scenarios, {} presets",
        a.sim_hours,
        a.seed,
        inputs.scenarios.len(),
        inputs.presets.len()
    );
    let started = std::time::Instant::now();
    let report = soak::soak(&inputs, sim_s, a.seed, |done_s| {
        if ((done_s / 60.0).round() as u64).is_multiple_of(10) {
            eprintln!(
                "soak: {:.0} of {:.0} min simulated, {:.0} s wall, {:.1} MB resident",
                done_s / 60.0,
                sim_s / 60.0,
                started.elapsed().as_secs_f64(),
                soak::rss_mb()
            );
        }
    });
    for line in report.lines() {
        out!("{line}");
    }
    Ok(if report.passed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn cmd_run_batch(a: RunBatchArgs) -> anyhow::Result<ExitCode> {
    use wlr_studio::workbench::{self, tasks};
    let name = a.tasks.display().to_string();
    let text = if a.tasks.as_os_str() == "-" {
        std::io::read_to_string(std::io::stdin())
    } else {
        std::fs::read_to_string(&a.tasks)
    }
    .map_err(|e| BadInput::Value(format!("cannot read {name}: {e}")))?;
    let mut all = tasks::parse_tasks(&text, &name).map_err(BadInput::Value)?;
    if let Some(i) = a.index {
        if i >= all.len() {
            return Err(BadInput::Value(format!(
                "--index {i}: {name} holds {} tasks (0 to {})",
                all.len(),
                all.len().saturating_sub(1)
            ))
            .into());
        }
        all = vec![all.swap_remove(i)];
    }
    let out_file = match &a.out {
        Some(dir) => {
            output::prepare_out_dir(dir)?;
            Some(dir.join(match a.index {
                Some(i) => format!("results-{i}.jsonl"),
                None => "results.jsonl".into(),
            }))
        }
        None => None,
    };
    let threads = a.threads.unwrap_or_else(workbench::available_threads);
    let stop = stop_on_ctrl_c("batch");
    let n = all.len();
    let mut lines = Vec::with_capacity(n);
    tasks::run_batch(all, threads, &stop, |run, outcome| {
        let line = tasks::result_line(run, &outcome);
        if out_file.is_some() {
            lines.push((run, line));
        } else {
            out!("{line}");
        }
    })
    .map_err(anyhow::Error::msg)?;
    let done = lines.len();
    if let Some(path) = &out_file {
        lines.sort_by_key(|(run, _)| *run);
        let text: String = lines.into_iter().map(|(_, l)| l + "\n").collect();
        output::write_atomic(path, text.as_bytes())?;
        eprintln!("wrote {} ({done} of {n} runs)", path.display());
    }
    if stop.load(Ordering::Relaxed) {
        eprintln!("interrupted: the finished runs' results are written");
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_run(a: RunArgs) -> anyhow::Result<ExitCode> {
    let scenario = load_scenario(&a.scenario, a.preset.as_deref(), &a.sets)?;
    let plan = match &a.screenshot_at {
        Some(times) => Some(headless::ScreenshotPlan {
            times_s: parse_times(times, scenario.settings.duration_s).map_err(BadInput::Value)?,
            width: a.size.0,
            height: a.size.1,
        }),
        None => None,
    };
    if let Some(preset) = &a.ab {
        let rerun = a.rerun.as_ref().map(|sink| (sink, a.rerun_every));
        let finished = run_ab(
            scenario,
            preset,
            plan.as_ref(),
            a.out,
            a.ghost_beside,
            rerun,
        )?;
        return Ok(if finished {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(130)
        });
    }
    let finished = run_scenario(
        scenario,
        plan.as_ref(),
        a.out,
        a.rerun.as_ref(),
        a.rerun_every,
    )?;
    Ok(if finished {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(130)
    })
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
) -> anyhow::Result<bool> {
    let mut renderer = match plan {
        Some(p) => Some(render::Headless::new(p.width, p.height)?),
        None => None,
    };
    let out = out.unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    output::prepare_out_dir(&out)?;
    let layout = telemetry::Layout::Single(Box::new(scenario.settings.clone()));
    let rerun = rerun_sink.map(|sink| (sink, rerun_every));
    let mut stream = open_stream(rerun, &scenario.name, &scenario.description, layout)?;
    // Ctrl-C stops the run between ticks; the recording and the files are still finished
    let stop = stop_on_ctrl_c("run");
    let (result, frames) = match (plan, renderer.as_mut()) {
        (Some(p), Some(r)) => {
            headless::simulate_with_screenshots(scenario, p, r, &stop, |_, rec| stream.record(rec))?
        }
        _ => (
            headless::simulate_until(scenario, &stop, |_, rec| stream.record(rec)),
            Vec::new(),
        ),
    };
    // the recording is finished on its own thread while the files are written
    stream.close();
    let m = &result.metrics;
    let csv = headless::trace_csv(&result.trace);
    let json = serde_json::to_string_pretty(m)?;
    let mut files: Vec<(String, &[u8])> = vec![
        ("trace.csv".into(), csv.as_bytes()),
        ("metrics.json".into(), json.as_bytes()),
    ];
    for (t, png) in &frames {
        files.push((headless::frame_name(*t), png));
    }
    let written = files
        .iter()
        .try_for_each(|(name, bytes)| output::write_atomic(&out.join(name), bytes));
    finish_stream(stream, written.map_err(anyhow::Error::from))?;
    write_stdout(&headless::summary(m));
    out!("wrote {}", out.display());
    if let Some(a) = &m.adapter {
        out!("rendered {} frames with {a}", frames.len());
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

/// The Rerun stream of a run (`rerun`: its sink and every how many ticks), or an inactive one;
/// a viewer not listening is a warning.
fn open_stream(
    rerun: Option<(&telemetry::Sink, u64)>,
    name: &str,
    description: &wlr_studio::model::description::RobotDescription,
    layout: telemetry::Layout,
) -> anyhow::Result<telemetry::Telemetry> {
    let Some((sink, every)) = rerun else {
        return Ok(telemetry::Telemetry::inactive());
    };
    let (t, warning) = telemetry::Telemetry::open_layout(sink, name, description, layout, every)?;
    if let Some(w) = warning {
        eprintln!("warning: {w}");
    }
    Ok(t)
}

/// Waits for the recording after the run's files were `written`, also when a file failed: it
/// is finished whole or removed. The files' error comes first; a stream that does not finish
/// within 10 s (a viewer gone) is a warning.
fn finish_stream(stream: telemetry::Telemetry, written: anyhow::Result<()>) -> anyhow::Result<()> {
    match stream.finish(std::time::Duration::from_secs(10)) {
        Err(telemetry::TelemetryError::TimedOut(_)) if written.is_ok() => {
            eprintln!("warning: the Rerun stream did not finish within 10 s (viewer gone?)");
            Ok(())
        }
        Err(e) if written.is_ok() => Err(e.into()),
        _ => written,
    }
}

/// An A/B run's files: `out/a/` and `out/b/` each a run's `trace.csv` and `metrics.json`,
/// the frames in `out`; each written atomically, the first error returned.
fn write_ab_files(
    out: &Path,
    ra: &headless::RunResult,
    rb: &headless::RunResult,
    frames: &[headless::Frame],
) -> anyhow::Result<()> {
    for (side, r) in [("a", ra), ("b", rb)] {
        let dir = out.join(side);
        output::write_atomic(
            &dir.join("trace.csv"),
            headless::trace_csv(&r.trace).as_bytes(),
        )?;
        let json = serde_json::to_string_pretty(&r.metrics)?;
        output::write_atomic(&dir.join("metrics.json"), json.as_bytes())?;
    }
    for (t, png) in frames {
        output::write_atomic(&out.join(headless::frame_name(*t)), png)?;
    }
    Ok(())
}

/// `run --ab PRESET`: A = `b` with the preset's values, B = `b`; the preset read and applied
/// (a bad one: exit 2, nothing written) before the renderer, the output folders, the Rerun
/// stream of both (`rerun`), the two runs in lockstep and their files. Returns false when
/// Ctrl-C stopped it.
fn run_ab(
    b: Scenario,
    preset: &Path,
    plan: Option<&headless::ScreenshotPlan>,
    out: Option<PathBuf>,
    ghost_beside: bool,
    rerun: Option<(&telemetry::Sink, u64)>,
) -> anyhow::Result<bool> {
    let p = wlr_studio::presets::Preset::load(preset).map_err(BadInput::from)?;
    let mut a = b.clone();
    p.apply(&mut a.settings).map_err(|e| {
        BadInput::Value(format!(
            "the preset {} does not apply: {e}",
            preset.display()
        ))
    })?;
    let differences = wlr_studio::ab::differences(&a.settings, &b.settings);
    let mut renderer = match plan {
        Some(p) => Some(render::Headless::new(p.width, p.height)?),
        None => None,
    };
    let out = out.unwrap_or_else(|| PathBuf::from("out").join(format!("{}-ab", b.name)));
    for dir in [out.join("a"), out.join("b")] {
        output::prepare_out_dir(&dir)?;
    }
    let layout = telemetry::Layout::Ab {
        a: Box::new(a.settings.clone()),
        b: Box::new(b.settings.clone()),
        a_beside: ghost_beside,
    };
    let name = format!("{}-ab", b.name);
    let mut stream = open_stream(rerun, &name, &b.description, layout)?;
    // A's new ticks (those since the last of B's), then B's
    let mut a_streamed = 0;
    let record = |_: &Session, rec_b: &TickRecord, trace_a: &[TickRecord]| {
        trace_a[a_streamed..]
            .iter()
            .for_each(|r| stream.record_a(r));
        a_streamed = trace_a.len();
        stream.record(rec_b);
    };
    let stop = stop_on_ctrl_c("run");
    let (ra, rb, frames) = match (plan, renderer.as_mut()) {
        (Some(p), Some(r)) => {
            headless::simulate_ab_with_screenshots(a, b, p, r, &stop, ghost_beside, record)?
        }
        _ => {
            let (ra, rb) = headless::simulate_ab(a, b, &stop, record);
            (ra, rb, Vec::new())
        }
    };
    stream.close();
    let written = write_ab_files(&out, &ra, &rb, &frames);
    finish_stream(stream, written)?;
    write_stdout(&headless::ab_summary(
        &ra.metrics,
        &rb.metrics,
        &differences,
    ));
    out!(
        "wrote {} (a/: A, with {}; b/: B)",
        out.display(),
        preset.display()
    );
    if !frames.is_empty() {
        out!("rendered {} frames, A as the ghost", frames.len());
    }
    let interrupted = ra.metrics.interrupted || rb.metrics.interrupted;
    if interrupted {
        eprintln!("interrupted: wrote what was simulated");
    }
    Ok(!interrupted)
}

fn cmd_gui(path: String, w: WindowOptions) -> anyhow::Result<ExitCode> {
    let scenario = Scenario::load(Path::new(&path), &[]).map_err(BadInput::from)?;
    let options = app::GuiOptions {
        quit_after_s: w.quit_after_s,
        screenshot: w.screenshot,
        report: w.report,
        rerun: w.rerun,
        hide_3d: w.hide.contains(&HidePart::View3d),
        hide_plots: w.hide.contains(&HidePart::Plots),
        full_detail: w.full_detail,
        fresh: w.fresh,
        ab: match &w.ab {
            Some(p) => Some(wlr_studio::presets::Preset::load(p).map_err(BadInput::from)?),
            None => None,
        },
        tune: match &w.tune {
            Some(ids) => {
                use wlr_studio::workbench::tune::parse_params;
                // the tuner's message names its own option: here it is --tune
                let named = |e: wlr_studio::workbench::tune::TuneError| {
                    BadInput::Value(e.to_string().replacen("--params", "--tune", 1))
                };
                let params = parse_params(ids).map_err(named)?;
                Some(wlr_studio::ui::TuneForm {
                    params,
                    budget: w.tune_budget,
                    ..Default::default()
                })
            }
            None => None,
        },
        tune_dir: w.tune_out,
        quit_after_tune: w.quit_after_tune,
    };
    let size = (w.size.0 as f32, w.size.1 as f32);
    let code = app::run(scenario, &path, options, size).map_err(anyhow::Error::msg)?;
    Ok(ExitCode::from(u8::try_from(code).unwrap_or(1)))
}

/// `bench --sweep`: the sweep's pool on one thread and on `--threads`, beside the machine's own
/// scaling.
fn cmd_bench_sweep(a: &BenchArgs) -> anyhow::Result<ExitCode> {
    let threads = a
        .threads
        .unwrap_or_else(wlr_studio::workbench::available_threads);
    // a batch of 8 runs per thread keeps every thread busy to the batch's end but for
    // the last run's length, and lasts long enough (about 0.6 s on these machines) that
    // a second's change of the machine's speed is a part of it, not all of it
    let r =
        bench::sweep_throughput(threads, 8 * threads.max(2), a.runs).map_err(anyhow::Error::msg)?;
    if a.json {
        out!("{}", serde_json::to_string(&r)?);
    } else {
        out!(
            "sweep throughput: {:.2} runs/s on 1 thread, {:.2} runs/s on {} threads \
             ({:.0} steps/s): {:.2}x, the pairs' own ratios {:.2}x (medians of {} \
             alternated pairs of {}-run batches of paper_velocity)",
            r.runs_per_s_1_thread,
            r.runs_per_s_n_threads,
            r.threads,
            r.steps_per_s_n_threads,
            r.ratio,
            r.ratio_pairs,
            r.repeats,
            r.batch
        );
        out!(
            "the machine's own scaling in the same pairs (a pure-compute kernel on 1 and \
             on {} threads): {:.2}x, the pairs' {:.2}x; the sweep used {:.0} % of it",
            r.threads,
            r.control_ratio,
            r.control_ratio_pairs,
            100.0 * r.efficiency
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_bench(a: BenchArgs) -> anyhow::Result<ExitCode> {
    if a.sweep {
        return cmd_bench_sweep(&a);
    }
    // a bad --set is refused before anything is timed
    bench::scenario(&a.sets).map_err(BadInput::from)?;
    let r = bench::run(a.runs, &a.sets).map_err(anyhow::Error::msg)?;
    let rendered = if a.render {
        Some(bench::render(1280, 720, a.runs.max(5))?)
    } else {
        None
    };
    if a.json {
        let mut v = serde_json::json!({
            "steps_per_s": r.steps_per_s,
            "controller_tick_ns": r.controller_tick_ns,
            "controller_tick_ns_noisy": r.controller_tick_ns_noisy,
            "hardware_tick_ns": r.hardware_tick_ns,
            "steps_per_s_whole_run": r.steps_per_s_whole_run,
            "steps_per_s_realistic": r.steps_per_s_realistic,
            "realistic_ratio": r.realistic_ratio,
            "steps_per_s_min": r.steps_per_s_min,
            "steps_per_s_max": r.steps_per_s_max,
            "runs": r.runs,
            "steps_per_run": r.steps_per_run,
        });
        if let Some((ms, adapter)) = &rendered {
            v["render_1280x720_ms"] = serde_json::json!(ms);
            v["adapter"] = serde_json::to_value(adapter)?;
        }
        out!("{v}");
    } else {
        out!(
            "simulation with controller: {:.0} steps/s (median of {} runs of {} steps; min {:.0}, max {:.0})",
            r.steps_per_s, r.runs, r.steps_per_run, r.steps_per_s_min, r.steps_per_s_max
        );
        out!(
            "a whole run as `run` and `sweep` make it (the record and the metrics too): {:.0} \
             steps/s (median)",
            r.steps_per_s_whole_run
        );
        out!(
            "with realistic sensors and motors: {:.0} steps/s (median, runs alternated with the \
             ideal ones): {:.2}x the ideal",
            r.steps_per_s_realistic,
            r.realistic_ratio
        );
        out!(
            "controller alone: {:.0} ns per tick on exact readings, {:.0} ns on noisy ones \
             (medians); the sensor and motor models {:.0} ns per tick",
            r.controller_tick_ns,
            r.controller_tick_ns_noisy,
            r.hardware_tick_ns
        );
        if let Some((ms, a)) = &rendered {
            out!(
                "render and read back 1280x720: {ms:.1} ms (median; {} via {}, {})",
                a.name,
                a.backend,
                a.device_type
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_report(a: ReportArgs) -> anyhow::Result<ExitCode> {
    use wlr_studio::report;
    // every input checked before any run: the preset, the scenarios with it, the folder
    let preset = match &a.preset {
        Some(p) => Some(wlr_studio::presets::Preset::load(p).map_err(BadInput::from)?),
        None => None,
    };
    let name = a.preset.as_ref().map(|p| {
        p.file_name().map_or(p.display().to_string(), |n| {
            n.to_string_lossy().into_owned()
        })
    });
    let inputs = report::inputs(name.as_deref().zip(preset.as_ref())).map_err(BadInput::from)?;
    output::prepare_out_dir(&a.out).map_err(|e| BadInput::Value(format!("--out: {e}")))?;
    let runs = report::run(inputs);
    let now_s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let page = report::html(&runs, &report::Machine::this(), now_s)?;
    let path = a.out.join("report.html");
    output::write_atomic(&path, page.as_bytes())?;
    write_stdout(&report::summary(&runs));
    out!("wrote {}", path.display());
    Ok(ExitCode::SUCCESS)
}

fn cmd_tune(a: TuneArgs) -> anyhow::Result<ExitCode> {
    use wlr_studio::workbench::{self, sweep, tasks, tune};
    let bad = |e: tune::TuneError| -> anyhow::Error {
        if e.is_bad_input() {
            BadInput::Value(e.to_string()).into()
        } else {
            e.into()
        }
    };
    let params = tune::parse_params(&a.params).map_err(bad)?;
    let scenarios = a
        .scenarios
        .iter()
        .map(|p| {
            let spec = tasks::BaseSpec::new(p, None, &a.sets);
            spec.load().map(|s| (spec, s))
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(BadInput::from)?;
    let names: Vec<String> = scenarios.iter().map(|(_, s)| s.name.clone()).collect();
    let mut t =
        tune::Tune::prepare(scenarios, params, &a.cost, a.budget, a.seed, &a.out).map_err(bad)?;
    if let Some(path) = &a.backend.emit_tasks {
        t = t.emit_tasks_to(path.clone());
    }
    let threads = a.threads.unwrap_or_else(workbench::available_threads);
    let mut backend = connect_backend(&a.backend, threads)?;
    eprintln!(
        "tune: {} evaluations of {} on {}, seed {}",
        a.budget,
        names.join(" + "),
        backend.describe(),
        a.seed
    );
    let stop = stop_on_ctrl_c("tune");
    let started = std::time::Instant::now();
    let o = match t.run(&mut backend, &stop) {
        Ok(o) => o,
        Err(e) if stop.load(Ordering::Relaxed) => {
            eprintln!("interrupted: {e}");
            return Ok(ExitCode::from(130));
        }
        Err(e) => return Err(e.into()),
    };
    out!(
        "{} evaluations in {:.1} s; start cost {:.4}, best cost {:.4} (generation {}, candidate {})",
        o.evaluations,
        started.elapsed().as_secs_f64(),
        o.start_cost,
        o.best.cost,
        o.best.generation,
        o.best.index
    );
    out!("best values: {}", sweep::describe(&o.best_values));
    for f in &o.files {
        out!("wrote {}", f.display());
    }
    if o.interrupted {
        eprintln!("interrupted: the files hold the finished evaluations");
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}
