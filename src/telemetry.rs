//! The Rerun stream: every trace, the robot's links as 3D shapes, the gains and their changes,
//! live to a viewer or to an `.rrd` file.
//!
//! The simulation's thread only copies each kept tick's record into a batch; the stream's own
//! thread, at a lower scheduling priority, turns each batch into columns (one chunk per entity
//! per batch of at most [`BATCH_TICKS`] ticks or [`BATCH_MAX_AGE`], `send_sorted_columns`)
//! and hands them to Rerun, whose threads inherit that priority. Batches go through a bounded queue: the
//! simulation never waits for a viewer (if the queue is full, a viewer that stopped reading,
//! the batch is dropped and a warning is given once); a file's stream waits instead, so a
//! recording keeps every tick. A `connect` sink is probed first; with no viewer listening the
//! run warns once and goes on without streaming.
//!
//! Where the time of a saved run goes (issue 12, `scripts/bench-rerun.sh`): Rerun's file writer
//! does most of the recording's work (per chunk: its schema, re-reading it for the footer's
//! manifest; per row: LZ4 and the write). Opening the stream on its own thread, 2,000-tick
//! batches, the priority, and finishing the file while the run writes its own files took the
//! extra wall time of `paper_velocity` from about 20 % to about 5 %.
//!
//! Entity paths: every signal of the catalogue (`crate::signals`) at its path, plus `events`,
//! `world/robot/<link>`, `world/robot/torso/eye` (the 3D view's camera), `world/com`,
//! `world/ground`, `config/gains`, `config/gain_values`, `config/changes`; timelines
//! `sim_time` (seconds) and `step` (control ticks).

use crate::model::description::{Link, RobotDescription, Shape};
use crate::registry::{ParamId, Settings};
use crate::session::TickRecord;
use crate::signals::SIGNALS;
use crate::sim::{leg_link, LegLink, LINK_NAMES, TORSO_LINK};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial3DView, TimePanel,
    TimeSeriesView, Vertical,
};
use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
use rerun::log::{Chunk, ChunkId, LogMsg, RowId};
use rerun::{RecordingStream, TimeColumn};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SendError, SyncSender, TrySendError};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Ticks per column batch at most (2 s at 1 kHz): each batch is one chunk per entity, and
/// Rerun's file writer spends more on each chunk (its schema, the footer's manifest entry) than
/// on its rows, so 2,000 ticks cost about half the writer's time of 500.
pub const BATCH_TICKS: usize = 2000;
/// A batch is sent once its first tick is this old (wall clock), full or not: a viewer watching
/// a run in real time sees it this late at most. A headless run fills its batches first.
pub const BATCH_MAX_AGE: Duration = Duration::from_millis(250);
/// Batches the queue to the Rerun thread holds (at most 32 s of simulated trace, 42 MB) before
/// a viewer's stream drops or a file's waits.
const QUEUE_BATCHES: usize = 16;

/// Where the stream goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Sink {
    /// Start the viewer (`rerun` on PATH) and stream to it.
    Spawn,
    /// Stream to a running viewer at this URL.
    Connect(String),
    /// Write an `.rrd` file.
    Save(PathBuf),
}

impl Sink {
    /// Parses `spawn`, `connect`, `connect=URL` or `save=FILE.rrd`.
    pub fn parse(arg: &str) -> Result<Sink, String> {
        match arg.split_once('=') {
            None if arg == "spawn" => Ok(Sink::Spawn),
            None if arg == "connect" => Ok(Sink::Connect(rerun::DEFAULT_CONNECT_URL.to_string())),
            Some(("connect", url)) if !url.is_empty() => Ok(Sink::Connect(url.to_string())),
            Some(("save", path)) if !path.is_empty() => Ok(Sink::Save(PathBuf::from(path))),
            _ => Err(format!(
                "--rerun: `{arg}` is not one of spawn, connect, connect=URL, save=FILE.rrd"
            )),
        }
    }
}

/// Why the stream could not start. A missing viewer for `connect` is not one of these: it is a
/// warning, and the run goes on.
#[derive(Debug, thiserror::Error)]
pub enum TelemetryError {
    #[error("cannot write the Rerun recording {path}: {message}")]
    File { path: String, message: String },
    #[error(
        "cannot start the Rerun viewer: {0} (install it with `pip install rerun-sdk==0.36.3`)"
    )]
    Spawn(String),
    #[error("Rerun: {0}")]
    Other(String),
}

/// The host:port of a viewer URL such as `rerun+http://127.0.0.1:9876/proxy`.
pub fn url_address(url: &str) -> Option<String> {
    let rest = url.split_once("://").map_or(url, |(_, r)| r);
    let hostport = rest.split('/').next()?;
    if hostport.contains(':') {
        Some(hostport.to_string())
    } else {
        Some(format!("{hostport}:{}", rerun::DEFAULT_SERVER_PORT))
    }
}

/// Whether something listens at `url` (a TCP connect with a short timeout).
pub fn viewer_reachable(url: &str) -> bool {
    use std::net::ToSocketAddrs;
    let Some(addr) = url_address(url) else {
        return false;
    };
    let Ok(addrs) = addr.to_socket_addrs() else {
        return false;
    };
    addrs
        .into_iter()
        .any(|a| std::net::TcpStream::connect_timeout(&a, Duration::from_millis(300)).is_ok())
}

/// A batch of ticks: the kept ticks' records as they came (the stream's thread turns them into
/// columns, so the simulation's thread only copies each record once), and every event.
struct Batch {
    /// Each kept tick's control step (the `step` timeline) and record.
    ticks: Vec<(i64, TickRecord)>,
    events: Vec<(f64, i64, String)>,
}

enum Msg {
    Batch(Box<Batch>),
    /// A settings change: logged as an event at its time, and the table replaced.
    Config(f64, i64, Box<Settings>, String),
}

/// The streaming handle the run holds.
pub struct Telemetry {
    tx: Option<SyncSender<Msg>>,
    thread: Option<std::thread::JoinHandle<()>>,
    batch: Batch,
    /// When the batch's first tick was recorded.
    batch_started: Option<Instant>,
    /// Emptied tick buffers handed back by the stream's thread, reused for the next batches
    /// (no fresh memory, so no page faults, on the simulation's thread).
    recycled: Option<Receiver<Vec<(i64, TickRecord)>>>,
    every: u64,
    ticks: u64,
    dropped_warned: Arc<AtomicBool>,
    /// A file waits for its writer when the queue is full (every tick is kept); a viewer's
    /// stream drops instead (the simulation never waits for a viewer).
    blocking: bool,
}

fn empty_batch(ticks: Vec<(i64, TickRecord)>) -> Batch {
    Batch {
        ticks,
        events: Vec::new(),
    }
}

/// One time-series panel of the default blueprint: its title and which streamed entity paths
/// (the signal catalogue's `crate::signals`, no leading `/`) it shows.
pub struct Panel {
    pub title: &'static str,
    pub shows: fn(&str) -> bool,
}

/// The default blueprint's time-series panels, top to bottom.
pub const PANELS: [Panel; 5] = [
    Panel {
        title: "Speed (m/s)",
        shows: |p| p.starts_with("tracking/speed/"),
    },
    Panel {
        title: "Height and pitch errors (m, rad)",
        shows: |p| p == "tracking/error/height" || p == "tracking/error/pitch",
    },
    Panel {
        title: "Sliding variable s and c-hat",
        shows: |p| p.starts_with("smc/"),
    },
    Panel {
        title: "Joint torques (N m)",
        shows: |p| p.starts_with("joints/") && p.ends_with("/torque"),
    },
    Panel {
        title: "Friction |F|/N",
        shows: |p| {
            p.starts_with("contact/limits/") || (p.starts_with("contact/") && p.contains("/ratio_"))
        },
    },
];

/// Each panel's title and the query expressions of its contents: one `+ /path` per streamed
/// path it shows, in `paths` order. Explicit paths, since Rerun's queries take `*` only as a
/// trailing `/**` (`/joints/*/torque` matches nothing).
pub fn panel_contents(paths: &[&str]) -> Vec<(&'static str, Vec<String>)> {
    PANELS
        .iter()
        .map(|panel| {
            let rules = paths
                .iter()
                .filter(|p| (panel.shows)(p))
                .map(|p| format!("+ /{p}"))
                .collect();
            (panel.title, rules)
        })
        .collect()
}

/// The 3D view's follow camera: a pinhole fixed to the torso (so it follows the robot along its
/// path; it pitches with the torso, a few hundredths of a radian in the paper's scenarios),
/// `EYE_DISTANCE_M` to the robot's right looking along +y (the paper's side view), tilted
/// `EYE_TILT_RAD` down at a point `EYE_AIM_BELOW_TORSO_M` below the torso (about mid-height of
/// the 1.3 m robot). The default blueprint's 3D view looks through it; orbiting the view leaves
/// it.
pub const EYE_ENTITY: &str = "world/robot/torso/eye";
const EYE_DISTANCE_M: f32 = 3.5;
const EYE_TILT_RAD: f32 = 0.2;
const EYE_AIM_BELOW_TORSO_M: f32 = 0.55;
/// Vertical field of view: 0.7 rad at 3.5 m spans 2.5 m, twice the robot's height.
const EYE_FOV_Y_RAD: f32 = 0.7;

/// The default blueprint for the streamed series `paths`: the 3D view of `/world` beside the
/// [`PANELS`], each listing its paths explicitly ([`panel_contents`]). Also returns the 3D
/// view's blueprint path, which `send_blueprint` needs to set its eye.
pub fn blueprint(paths: &[&str]) -> (Blueprint, String) {
    let view_3d: ContainerLike = Spatial3DView::new("Robot").with_origin("/world").into();
    let view_3d_path = match &view_3d {
        ContainerLike::View(v) => v.blueprint_path().to_string(),
        _ => unreachable!("a Spatial3DView converts to ContainerLike::View"),
    };
    let panels: Vec<ContainerLike> = panel_contents(paths)
        .into_iter()
        .map(|(title, rules)| TimeSeriesView::new(title).with_contents(rules).into())
        .collect();
    let bp = Blueprint::new(
        Horizontal::new([view_3d, Vertical::new(panels).into()]).with_column_shares([0.55, 0.45]),
    )
    .with_time_panel(TimePanel::new().with_timeline("sim_time"));
    (bp, view_3d_path)
}

/// Sends the default blueprint ([`blueprint`] of every streamed series) to `rec`, with the 3D
/// view's eye tracking [`EYE_ENTITY`]. Rerun 0.36's Rust blueprint API cannot set a 3D view's
/// `EyeControls3D`, so the blueprint's messages are taken from a memory stream, the eye property
/// is added into the same blueprint store, and all are sent before the activation command.
fn send_blueprint(rec: &RecordingStream, paths: &[&str]) -> Result<(), TelemetryError> {
    let other = |e: rerun::RecordingStreamError| TelemetryError::Other(e.to_string());
    let (bp, view_3d) = blueprint(paths);
    let (mem, storage) = rerun::RecordingStreamBuilder::new(APP_ID)
        .memory()
        .map_err(other)?;
    bp.send(
        &mem,
        BlueprintActivation {
            make_active: true,
            make_default: true,
        },
    )
    .map_err(other)?;
    let mut msgs: Vec<LogMsg> = storage
        .take()
        .into_iter()
        .filter(|m| m.store_id().is_blueprint())
        .collect();
    let Some(LogMsg::BlueprintActivationCommand(activation)) = msgs.pop() else {
        return Err(TelemetryError::Other(
            "the blueprint has no activation command".into(),
        ));
    };
    let (eye, eye_storage) = rerun::RecordingStreamBuilder::new(APP_ID)
        .blueprint()
        .memory()
        .map_err(other)?;
    eye.set_time_sequence("blueprint", 0);
    eye.log(
        format!("{view_3d}/EyeControls3D"),
        &EyeControls3D::new().with_tracking_entity(format!("/{EYE_ENTITY}")),
    )
    .map_err(other)?;
    for m in eye_storage.take() {
        if let LogMsg::ArrowMsg(_, arrow) = m {
            msgs.push(LogMsg::ArrowMsg(activation.blueprint_id.clone(), arrow));
        }
    }
    rec.send_blueprint(msgs, activation);
    Ok(())
}

/// The application id of every stream (the viewer keys blueprints by it).
const APP_ID: &str = "wlr-studio";

/// What the stream's thread needs to open the stream: the sink, and the statics it logs first.
struct StreamSetup {
    sink: Sink,
    name: String,
    description: RobotDescription,
    settings: Settings,
}

impl StreamSetup {
    /// The recording stream, with the blueprint and the statics (the robot's shapes, the
    /// ground, the camera, the settings) sent.
    fn open(&self) -> Result<RecordingStream, TelemetryError> {
        let builder = rerun::RecordingStreamBuilder::new(APP_ID).recording_name(&self.name);
        let rec = match &self.sink {
            Sink::Save(path) => {
                // an earlier recording is removed rather than truncated: ext4 writes a file
                // that was truncated and rewritten out at its close, and the run's own files
                // (`trace.csv`, synced) would then wait for the whole recording to reach disk
                let _ = std::fs::remove_file(path);
                builder.save(path).map_err(|e| TelemetryError::File {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?
            }
            Sink::Spawn => builder
                .spawn()
                .map_err(|e| TelemetryError::Spawn(first_line(&e.to_string())))?,
            Sink::Connect(url) => builder
                .connect_grpc_opts(url.clone())
                .map_err(|e| TelemetryError::Other(e.to_string()))?,
        };
        let paths: Vec<&str> = SIGNALS.iter().map(|s| s.path).collect();
        send_blueprint(&rec, &paths)?;
        log_statics(&rec, &self.description, &self.settings);
        // the statics wait in Rerun's batcher, behind every trace batch, unless flushed now: a
        // viewer would then show no robot until the end of the file or stream
        let _ = rec.flush_async();
        Ok(rec)
    }
}

/// Tick buffers the stream's thread prepares before the first batch, so that the simulation's
/// first batches do not wait on fresh memory either.
const SPARE_BUFFERS: usize = 2;

/// A tick buffer of [`BATCH_TICKS`] whose memory is already touched: the page faults of a fresh
/// 2.6 MB buffer (about 640 of them) are taken on the stream's thread, not the simulation's.
fn touched_buffer() -> Vec<(i64, TickRecord)> {
    // black_box: otherwise the allocation and the zeroing fuse into a `calloc`, which on fresh
    // pages writes nothing and so touches nothing
    let mut buffer = std::hint::black_box(Vec::with_capacity(BATCH_TICKS));
    for slot in buffer.spare_capacity_mut() {
        *slot = std::mem::MaybeUninit::zeroed();
    }
    buffer
}

/// The niceness the stream's thread (and Rerun's threads it spawns) runs at: 10 weighs it about
/// a tenth of a normal thread when the cores are contended, and changes nothing when one is
/// free. Its work (about 3 % of a core at 1 kHz in real time) keeps up even so.
#[cfg(target_os = "linux")]
const STREAM_NICENESS: libc::c_int = 10;

/// Lowers the calling thread's scheduling priority to [`STREAM_NICENESS`]. On Linux the nice
/// value is a per-thread attribute (`setpriority(PRIO_PROCESS, 0, ..)` changes the calling
/// thread only, and threads it spawns inherit it); elsewhere this does nothing. A failure
/// (a sandbox that forbids it) leaves the priority as it was.
fn lower_thread_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority takes plain integers and touches no memory of ours
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, 0, STREAM_NICENESS);
    }
}

impl Telemetry {
    /// Opens the sink. `connect` with no viewer returns an inactive stream and a warning; a
    /// file that cannot be written or a viewer that cannot be spawned is an error.
    ///
    /// The stream is built on its own thread, which first lowers its scheduling priority
    /// (`lower_thread_priority`): Rerun's threads (its batcher, its file writer) are spawned
    /// from it and inherit the priority, so on a machine with fewer free cores than busy threads
    /// the recording yields to the simulation instead of slowing it down. A file is checked
    /// here (its folder exists, it can be written) and its stream finished on that thread
    /// while the run starts; a viewer to spawn or connect to is waited for, so that its error
    /// comes before the run.
    pub fn open(
        sink: &Sink,
        name: &str,
        description: &RobotDescription,
        settings: &Settings,
        every: u64,
    ) -> Result<(Telemetry, Option<String>), TelemetryError> {
        match sink {
            // fail early and clearly: the folder must exist and the file be writable. Not
            // truncated here: cutting an earlier recording of 15 MB takes ext4 about 9 ms, which
            // the stream's thread pays instead when Rerun's file sink creates the file anew
            Sink::Save(path) => {
                let open = std::fs::OpenOptions::new()
                    .write(true)
                    .create(true)
                    .truncate(false)
                    .open(path);
                open.map_err(|e| TelemetryError::File {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?;
            }
            Sink::Connect(url) if !viewer_reachable(url) => {
                return Ok((
                    Telemetry::inactive(),
                    Some(format!(
                        "no Rerun viewer listening at {url}: the run goes on without streaming"
                    )),
                ));
            }
            _ => {}
        }
        let (tx, rx) = std::sync::mpsc::sync_channel(QUEUE_BATCHES);
        let (recycle_tx, recycled) = std::sync::mpsc::sync_channel(QUEUE_BATCHES);
        let (ready_tx, ready_rx) = std::sync::mpsc::sync_channel(1);
        let setup = StreamSetup {
            sink: sink.clone(),
            name: name.to_string(),
            description: description.clone(),
            settings: settings.clone(),
        };
        let thread = std::thread::Builder::new()
            .name("wlr-rerun".into())
            .spawn(move || {
                lower_thread_priority();
                for _ in 0..SPARE_BUFFERS {
                    let _ = recycle_tx.try_send(touched_buffer());
                }
                match setup.open() {
                    Ok(rec) => {
                        let _ = ready_tx.send(Ok(()));
                        writer(rec, rx, recycle_tx);
                    }
                    Err(e) => {
                        if let Err(SendError(Err(e))) = ready_tx.send(Err(e)) {
                            // nobody waits (a file): the run goes on, unrecorded
                            eprintln!("warning: {e}: the run goes on without recording");
                        }
                    }
                }
            })
            .map_err(|e| TelemetryError::Other(e.to_string()))?;
        let file = matches!(sink, Sink::Save(_));
        if !file {
            match ready_rx.recv() {
                Ok(Ok(())) => {}
                Ok(Err(e)) => {
                    let _ = thread.join();
                    return Err(e);
                }
                Err(_) => return Err(TelemetryError::Other("the stream's thread ended".into())),
            }
        }
        Ok((
            Telemetry {
                tx: Some(tx),
                thread: Some(thread),
                batch: empty_batch(Vec::new()),
                batch_started: None,
                recycled: Some(recycled),
                every: every.max(1),
                ticks: 0,
                dropped_warned: Arc::new(AtomicBool::new(false)),
                blocking: file,
            },
            None,
        ))
    }

    /// A stream that records nothing.
    pub fn inactive() -> Telemetry {
        Telemetry {
            tx: None,
            thread: None,
            batch: empty_batch(Vec::new()),
            batch_started: None,
            recycled: None,
            every: 1,
            ticks: 0,
            dropped_warned: Arc::new(AtomicBool::new(false)),
            blocking: false,
        }
    }

    /// Records one tick (every `every`-th is kept; every event is).
    pub fn record(&mut self, rec: &TickRecord) {
        if self.tx.is_none() {
            return;
        }
        let k = self.ticks;
        self.ticks += 1;
        if rec.control.replanned {
            self.batch.events.push((
                rec.t_s,
                k as i64,
                format!("replanned: x_bmax'' = {:.3} m/s^2", rec.control.a_max_mps2),
            ));
        }
        if rec.control.decel_started {
            self.batch.events.push((
                rec.t_s,
                k as i64,
                "deceleration phase starts (Eq. 28)".into(),
            ));
        }
        if !k.is_multiple_of(self.every) {
            return;
        }
        if self.batch.ticks.is_empty() {
            self.batch_started = Some(Instant::now());
            if self.batch.ticks.capacity() == 0 {
                self.batch.ticks = self
                    .recycled
                    .as_ref()
                    .and_then(|r| r.try_recv().ok())
                    .unwrap_or_else(|| Vec::with_capacity(BATCH_TICKS));
            }
        }
        self.batch.ticks.push((k as i64, *rec));
        if self.batch.ticks.len() >= BATCH_TICKS || self.batch_is_old() {
            self.send_pending();
        }
    }

    /// Logs a change of settings at time `t_s` (the window's sliders): an event naming each
    /// changed parameter with its old and new value, and the table replaced.
    pub fn settings_changed(
        &mut self,
        t_s: f64,
        before: &Settings,
        after: &Settings,
        changed: &[ParamId],
    ) {
        if changed.is_empty() {
            return;
        }
        self.send_pending();
        let what: Vec<String> = changed
            .iter()
            .map(|id| {
                let p = id.param();
                format!(
                    "{} = {} (was {})",
                    p.id,
                    p.format(after.get(*id)),
                    p.format(before.get(*id))
                )
            })
            .collect();
        let msg = Msg::Config(
            t_s,
            self.ticks as i64,
            Box::new(after.clone()),
            what.join("; "),
        );
        self.send(msg);
    }

    /// Whether ticks are being recorded.
    pub fn is_active(&self) -> bool {
        self.tx.is_some()
    }

    /// Whether the batch has waited [`BATCH_MAX_AGE`] (a clock read, about 25 ns, per kept
    /// tick).
    fn batch_is_old(&self) -> bool {
        self.batch_started
            .is_some_and(|t| t.elapsed() >= BATCH_MAX_AGE)
    }

    /// Sends the batch so far at once, full or not: when it is full or old, before a settings
    /// change, at the close, and from the window when its run pauses, faults or steps a single
    /// tick, so that a viewer sees the run up to where it stopped.
    pub fn send_pending(&mut self) {
        if self.tx.is_none() || self.batch.ticks.is_empty() && self.batch.events.is_empty() {
            return;
        }
        // the next batch's buffer is taken when its first tick comes: by then the stream's
        // thread has likely handed one back
        let batch = std::mem::replace(&mut self.batch, empty_batch(Vec::new()));
        self.send(Msg::Batch(Box::new(batch)));
    }

    /// Queues `msg` for the stream's thread. A file's stream waits while the queue is full; a
    /// viewer's never waits: a full queue (a viewer that stopped reading) drops `msg`, with
    /// one warning for the whole run.
    fn send(&mut self, msg: Msg) {
        let Some(tx) = &self.tx else { return };
        if self.blocking {
            if tx.send(msg).is_err() {
                self.tx = None;
            }
            return;
        }
        match tx.try_send(msg) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                if !self.dropped_warned.swap(true, Ordering::Relaxed) {
                    eprintln!("warning: the Rerun stream is not keeping up (viewer gone?): dropping trace batches");
                }
            }
            Err(TrySendError::Disconnected(_)) => self.tx = None,
        }
    }

    /// Sends what is left and closes the queue: the stream's thread then finishes the
    /// recording (a file's footer) on its own while the caller goes on. Nothing is recorded
    /// after this.
    pub fn close(&mut self) {
        self.send_pending();
        self.tx = None; // the writer ends when the queue closes
    }

    /// Closes the stream ([`Telemetry::close`]) and waits for its thread at most `timeout` (a
    /// viewer that went away must not hang the exit; a file is always finished: its writer
    /// never blocks).
    pub fn finish(mut self, timeout: Duration) -> bool {
        self.close();
        let Some(thread) = self.thread.take() else {
            return true;
        };
        let (done_tx, done_rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = thread.join();
            let _ = done_tx.send(());
        });
        done_rx.recv_timeout(timeout).is_ok()
    }
}

fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or("").to_string()
}

/// Every registry parameter's value as a markdown table.
fn settings_markdown(s: &Settings) -> String {
    let mut md = String::from("| parameter | symbol | value | paper |\n|---|---|---|---|\n");
    for id in ParamId::all() {
        let p = id.param();
        md.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            p.id,
            p.symbol,
            p.format(s.get(id)),
            p.equation
        ));
    }
    md
}

fn rgb(c: [f32; 4]) -> [u8; 3] {
    let s = |v: f32| (v.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0) as u8;
    [s(c[0]), s(c[1]), s(c[2])]
}

fn log_link_shape(rec: &RecordingStream, path: &str, link: &Link, color: [u8; 3]) {
    let origin = link.shape_origin_m.as_vec3().to_array();
    let _ = match link.shape {
        Shape::Box { size_m } => rec.log_static(
            path,
            &rerun::Boxes3D::from_centers_and_sizes([origin], [size_m.as_vec3().to_array()])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid),
        ),
        Shape::Cylinder { radius_m, length_m } => {
            // Rerun's cylinders run along +Z; the wheels' along +Y
            let q = if link.shape_axis_y {
                let h = std::f32::consts::FRAC_1_SQRT_2;
                rerun::Quaternion::from_xyzw([-h, 0.0, 0.0, h])
            } else {
                rerun::Quaternion::IDENTITY
            };
            rec.log_static(
                path,
                &rerun::Cylinders3D::from_lengths_and_radii([length_m as f32], [radius_m as f32])
                    .with_centers([origin])
                    .with_quaternions([q])
                    .with_colors([color])
                    .with_fill_mode(rerun::FillMode::Solid),
            )
        }
    };
}

fn log_statics(rec: &RecordingStream, d: &RobotDescription, settings: &Settings) {
    use crate::scene::palette;
    log_link_shape(
        rec,
        &format!("world/robot/{}/shape", LINK_NAMES[TORSO_LINK]),
        &d.torso,
        rgb(palette::TORSO),
    );
    for (i, leg) in d.legs.iter().enumerate() {
        log_link_shape(
            rec,
            &format!(
                "world/robot/{}/shape",
                LINK_NAMES[leg_link(i, LegLink::Thigh)]
            ),
            &leg.thigh,
            rgb(palette::THIGH),
        );
        log_link_shape(
            rec,
            &format!(
                "world/robot/{}/shape",
                LINK_NAMES[leg_link(i, LegLink::Crus)]
            ),
            &leg.crus,
            rgb(palette::CRUS),
        );
        log_link_shape(
            rec,
            &format!(
                "world/robot/{}/shape",
                LINK_NAMES[leg_link(i, LegLink::Wheel)]
            ),
            &leg.wheel,
            rgb(palette::WHEEL),
        );
    }
    let _ = rec.log_static(
        "world/ground",
        &rerun::Boxes3D::from_centers_and_half_sizes([[0.0, 0.0, -0.005]], [[60.0, 3.0, 0.005]])
            .with_colors([rgb(palette::GROUND)])
            .with_fill_mode(rerun::FillMode::Solid),
    );
    log_eye(rec);
    let _ = rec.log_static(
        "config/gains",
        &rerun::TextDocument::from_markdown(settings_markdown(settings)),
    );
    let mut any = rerun::AnyValues::default();
    for id in ParamId::all() {
        any = any.with_component::<rerun::components::Scalar>(id.param().id, [settings.get(id)]);
    }
    let _ = rec.log_static("config/gain_values", &any);
    let _ = rec.log_static(
        "tracking/speed",
        &rerun::SeriesLines::new().with_widths([1.5f32]),
    );
}

/// The follow camera [`EYE_ENTITY`], in the torso's frame: the camera's axes are right, forward,
/// up (RFU) = the torso's x, y, z before the tilt about x.
fn log_eye(rec: &RecordingStream) {
    let (sin, cos) = (-EYE_TILT_RAD).sin_cos();
    let eye_in_torso = [
        0.0,
        -EYE_DISTANCE_M * cos,
        -EYE_AIM_BELOW_TORSO_M - EYE_DISTANCE_M * sin,
    ];
    let _ = rec.log_static(
        EYE_ENTITY,
        &rerun::Transform3D::from_translation_rotation(
            eye_in_torso,
            rerun::RotationAxisAngle::new(
                [1.0, 0.0, 0.0],
                rerun::Angle::from_radians(-EYE_TILT_RAD),
            ),
        ),
    );
    let _ = rec.log_static(
        EYE_ENTITY,
        &rerun::Pinhole::from_fov_and_aspect_ratio(EYE_FOV_Y_RAD, 1.5)
            .with_camera_xyz(rerun::components::ViewCoordinates::RFU)
            // the frustum is drawn in the 3D view: 1 mm long, inside the eye's 10 mm near plane
            .with_image_plane_distance(0.001),
    );
}

/// The stream's thread: sends each batch (and hands its emptied tick buffer back to
/// `recycle`) and each settings change, in order, until the queue closes.
fn writer(rec: RecordingStream, rx: Receiver<Msg>, recycle: SyncSender<Vec<(i64, TickRecord)>>) {
    while let Ok(msg) = rx.recv() {
        match msg {
            Msg::Batch(b) => {
                send_batch(&rec, &b);
                let mut ticks = b.ticks;
                ticks.clear();
                let _ = recycle.try_send(ticks);
            }
            Msg::Config(t, step, cfg, what) => {
                rec.set_duration_secs("sim_time", t.max(0.0));
                rec.set_time_sequence("step", step);
                let _ = rec.log(
                    "config/changes",
                    &rerun::TextLog::new(what).with_level(rerun::TextLogLevel::INFO),
                );
                let _ = rec.log(
                    "config/gains",
                    &rerun::TextDocument::from_markdown(settings_markdown(&cfg)),
                );
            }
        }
    }
    // dropping `rec` flushes it; for a file this writes the footer
}

/// `rec.send_columns` for rows already in time order (a batch's ticks are): the same chunk,
/// with row ids counted up from a fresh one. Rerun's `send_columns` sorts a permutation of the
/// rows by time first (a comparison looks both timelines up in a map), which took a sixth of
/// the stream thread's time on rows that never needed it.
fn send_sorted_columns(
    rec: &RecordingStream,
    entity_path: impl Into<rerun::EntityPath>,
    times: [TimeColumn; 2],
    columns: impl IntoIterator<Item = rerun::SerializedComponentColumn>,
) {
    let components: rerun::log::ChunkComponents = columns
        .into_iter()
        .map(|column| (column.descriptor, column.list_array))
        .collect();
    let rows = times[0].num_rows();
    let row_ids: Vec<RowId> = std::iter::successors(Some(RowId::new()), |id| Some(id.next()))
        .take(rows)
        .collect();
    let timelines = times
        .into_iter()
        .map(|column| (*column.timeline().name(), column))
        .collect();
    if let Ok(chunk) = Chunk::from_native_row_ids(
        ChunkId::new(),
        entity_path.into(),
        Some(true),
        &row_ids,
        timelines,
        components,
    ) {
        rec.send_chunk(chunk);
    }
}

fn send_batch(rec: &RecordingStream, b: &Batch) {
    if !b.ticks.is_empty() {
        // built once a batch: each entity's chunk shares their buffers
        let time_columns = [
            TimeColumn::new_duration_secs("sim_time", b.ticks.iter().map(|(_, r)| r.t_s)),
            TimeColumn::new_sequence("step", b.ticks.iter().map(|(k, _)| *k)),
        ];
        let times = || time_columns.clone();
        for s in SIGNALS {
            let values = b.ticks.iter().map(|(_, r)| (s.read)(r));
            if let Ok(cols) = rerun::Scalars::new(values).columns_of_unit_batches() {
                send_sorted_columns(rec, s.path, times(), cols);
            }
        }
        for (l, link) in LINK_NAMES.iter().enumerate() {
            let poses = || b.ticks.iter().map(|(_, r)| r.truth.link_poses[l]);
            let cols = rerun::Transform3D::update_fields()
                .with_many_translation(poses().map(|(p, _)| p.as_vec3().to_array()))
                .with_many_quaternion(
                    poses().map(|(_, q)| rerun::Quaternion::from_xyzw(q.as_quat().to_array())),
                )
                .columns_of_unit_batches();
            if let Ok(cols) = cols {
                send_sorted_columns(rec, format!("world/robot/{link}"), times(), cols);
            }
        }
        let com = b
            .ticks
            .iter()
            .map(|(_, r)| r.truth.com_m.as_vec3().to_array());
        if let Ok(cols) = rerun::Points3D::new(com).columns_of_unit_batches() {
            send_sorted_columns(rec, "world/com", times(), cols);
        }
    }
    for (t, step, text) in &b.events {
        rec.set_duration_secs("sim_time", t.max(0.0));
        rec.set_time_sequence("step", *step);
        let _ = rec.log(
            "events",
            &rerun::TextLog::new(text.as_str()).with_level(rerun::TextLogLevel::INFO),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinks_parse() {
        assert_eq!(Sink::parse("spawn").unwrap(), Sink::Spawn);
        assert_eq!(
            Sink::parse("connect").unwrap(),
            Sink::Connect(rerun::DEFAULT_CONNECT_URL.into())
        );
        assert_eq!(
            Sink::parse("connect=rerun+http://10.0.0.2:9000/proxy").unwrap(),
            Sink::Connect("rerun+http://10.0.0.2:9000/proxy".into())
        );
        assert_eq!(
            Sink::parse("save=a.rrd").unwrap(),
            Sink::Save("a.rrd".into())
        );
        assert!(Sink::parse("save=").is_err() && Sink::parse("view").is_err());
        assert_eq!(
            url_address("rerun+http://127.0.0.1:9876/proxy").unwrap(),
            "127.0.0.1:9876"
        );
    }

    /// A stream whose queue (of `capacity` batches) the test reads itself.
    fn stream_into(capacity: usize, blocking: bool) -> (Telemetry, Receiver<Msg>) {
        let (tx, rx) = std::sync::mpsc::sync_channel(capacity);
        let mut t = Telemetry::inactive();
        t.tx = Some(tx);
        t.blocking = blocking;
        (t, rx)
    }

    /// A tick of the paper's speed run.
    fn a_tick() -> TickRecord {
        let scenario = crate::scenario::Scenario::from_str(
            crate::bench::BENCH_SCENARIO,
            std::path::Path::new("assets/scenarios/paper_velocity.toml"),
            &[],
        )
        .unwrap();
        crate::session::Session::new(scenario).step().unwrap()
    }

    fn batch_sizes(rx: &Receiver<Msg>) -> Vec<usize> {
        rx.try_iter()
            .filter_map(|m| match m {
                Msg::Batch(b) => Some(b.ticks.len()),
                Msg::Config(..) => None,
            })
            .collect()
    }

    #[test]
    fn a_batch_goes_when_full_or_a_quarter_second_old() {
        let tick = a_tick();
        let (mut t, rx) = stream_into(4, false);
        for _ in 0..BATCH_TICKS {
            t.record(&tick);
        }
        assert_eq!(batch_sizes(&rx), [BATCH_TICKS], "a full batch goes at once");
        t.record(&tick);
        assert_eq!(batch_sizes(&rx), [0; 0], "one tick waits");
        // a viewer watching in real time: the batch goes once it is BATCH_MAX_AGE old
        std::thread::sleep(BATCH_MAX_AGE + Duration::from_millis(10));
        t.record(&tick);
        assert_eq!(batch_sizes(&rx), [2]);
        t.record(&tick);
        t.record(&tick);
        t.send_pending();
        assert_eq!(batch_sizes(&rx), [2], "a pause sends what is pending");
        t.record(&tick);
        t.close();
        assert_eq!(batch_sizes(&rx), [1], "closing sends what is left");
    }

    #[test]
    fn a_file_keeps_every_batch_where_a_viewer_drops() {
        let tick = a_tick();
        // a viewer that reads nothing: a queue of one batch keeps the first, drops the rest
        let (mut viewer, rx) = stream_into(1, false);
        for _ in 0..3 * BATCH_TICKS {
            viewer.record(&tick);
        }
        viewer.close();
        assert_eq!(batch_sizes(&rx), [BATCH_TICKS]);
        // a file whose writer is slow (50 ms a batch): the simulation waits, nothing is lost
        let (mut file, rx) = stream_into(1, true);
        let slow_writer = std::thread::spawn(move || {
            let mut sizes = Vec::new();
            while let Ok(Msg::Batch(b)) = rx.recv() {
                std::thread::sleep(Duration::from_millis(50));
                sizes.push(b.ticks.len());
            }
            sizes
        });
        for _ in 0..3 * BATCH_TICKS {
            file.record(&tick);
        }
        file.close();
        assert_eq!(slow_writer.join().unwrap(), [BATCH_TICKS; 3]);
    }

    #[test]
    fn the_settings_table_names_every_parameter() {
        let s = Settings::defaults(&RobotDescription::paper());
        let md = settings_markdown(&s);
        for p in crate::registry::PARAMS {
            assert!(md.contains(&format!("| {} |", p.id)), "{}", p.id);
        }
    }
}
