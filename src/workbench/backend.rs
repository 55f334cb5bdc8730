//! Where a sweep's or a tune's runs execute: here on a pool of threads, or on a Ray cluster
//! through the project's driver (`python/wlr_ray.py`). Both take the same [`Job`]s and hand
//! back the same [`Outcome`]s, so everything after (rows, maps, costs) is one code path.
//!
//! The driver is one long-lived process per sweep or tune: it connects to the cluster (or
//! starts a local one) once, then runs rounds of tasks (a sweep is one round, a tune one per
//! CMA-ES generation). On its stdin it reads task lines ([`Task::to_json`]), each round ended by
//! `{"round_end": true}`; on its stdout it writes `{"ready": ...}` once connected, a result line
//! per run as its shard finishes, and `{"round_done": true}` after the round's last.

use super::run_pool_with;
use super::tasks::{parse_result, run_scenario, Outcome, Task};
use crate::scenario::Scenario;
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::Duration;

/// `python/wlr_ray.py`, built in: the binary alone can drive a cluster.
pub const DRIVER: &str = include_str!("../../python/wlr_ray.py");

/// One run: its task (what a remote worker loads) and its scenario prepared here (what the
/// local pool runs, and what checked the task before any run).
pub struct Job {
    pub task: Task,
    pub scenario: Scenario,
}

/// The Ray driver's settings.
#[derive(Debug, Clone)]
pub struct RaySettings {
    /// The cluster's address (`HOST:PORT` of `ray start --head`); None: a local cluster
    /// started by the driver on this machine's cores.
    pub address: Option<String>,
    /// The Python with `ray` installed.
    pub python: PathBuf,
    /// The driver script; None: the copy of `python/wlr_ray.py` built into the binary.
    pub driver: Option<PathBuf>,
    /// The `wlr-studio` binary the workers call (the same path on every node).
    pub binary: PathBuf,
    /// Runs per Ray task.
    pub batch: usize,
    /// How often a failed Ray task (a crash, a lost node) is retried.
    pub retries: usize,
}

/// Where the runs execute.
pub enum Backend {
    Local { threads: usize },
    Ray(RayDriver),
}

/// A running Ray driver.
pub struct RayDriver {
    child: Child,
    /// The folder holding the built-in driver's copy, removed at the end.
    script_dir: Option<PathBuf>,
    stdin: Option<ChildStdin>,
    lines: Receiver<String>,
    /// What the driver said of the cluster once connected.
    pub cluster: String,
}

/// Why a backend could not run.
#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    /// Not a backend this knows.
    #[error("{0}")]
    Spec(String),
    /// No cluster reachable, or the driver could not start: found before any run.
    #[error("{0}")]
    Connect(String),
    #[error("{0}")]
    Run(String),
}

impl RayDriver {
    /// Starts the driver and waits until it is connected to the cluster; its error (no
    /// cluster at the address, no `ray` installed) comes before any run.
    pub fn start(s: &RaySettings) -> Result<RayDriver, BackendError> {
        let (driver, script_dir) = match &s.driver {
            Some(d) => (d.clone(), None),
            None => {
                let dir = std::env::temp_dir().join(format!("wlr-ray-{}", std::process::id()));
                let path = dir.join("wlr_ray.py");
                std::fs::create_dir_all(&dir)
                    .and_then(|_| std::fs::write(&path, DRIVER))
                    .map_err(|e| {
                        BackendError::Connect(format!("cannot write the Ray driver: {e}"))
                    })?;
                (path, Some(dir))
            }
        };
        let mut cmd = Command::new(&s.python);
        cmd.arg(&driver)
            .arg("--serve")
            .arg("--binary")
            .arg(&s.binary)
            .arg("--batch")
            .arg(s.batch.to_string())
            .arg("--retries")
            .arg(s.retries.to_string());
        if let Some(a) = &s.address {
            cmd.arg("--address").arg(a);
        }
        let where_ = s.address.as_deref().unwrap_or("a local cluster");
        let mut child = cmd
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| {
                BackendError::Connect(format!(
                    "cannot start the Ray driver `{} {}`: {e} (scripts/test-all.sh installs \
                     ray in ~/.cache/wlr-studio/ray-venv; --ray-python names another Python)",
                    s.python.display(),
                    driver.display()
                ))
            })?;
        let stdout = child.stdout.take().expect("piped");
        let (tx, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let stdin = child.stdin.take();
        let mut d = RayDriver {
            child,
            script_dir,
            stdin,
            lines,
            cluster: String::new(),
        };
        match d.lines.recv() {
            Ok(l) if l.contains("\"ready\"") => {
                d.cluster = l;
                Ok(d)
            }
            _ => {
                let status = d.child.wait().ok();
                Err(BackendError::Connect(format!(
                    "the Ray driver could not reach {where_} ({}; its message is above)",
                    status.map_or("no status".into(), |s| s.to_string())
                )))
            }
        }
    }

    /// Sends one round of tasks and calls `done` for each result as it arrives; stops (and
    /// ends the driver, cancelling what it runs) when `stop` is set.
    fn round(
        &mut self,
        tasks: &[Task],
        stop: &AtomicBool,
        done: &mut dyn FnMut(usize, Outcome),
    ) -> Result<(), BackendError> {
        let broken = |e: std::io::Error| BackendError::Run(format!("the Ray driver: {e}"));
        let stdin = self
            .stdin
            .as_mut()
            .ok_or_else(|| BackendError::Run("the Ray driver has ended".into()))?;
        let mut text = String::new();
        for t in tasks {
            text.push_str(&t.to_json());
            text.push('\n');
        }
        text.push_str("{\"round_end\": true}\n");
        stdin.write_all(text.as_bytes()).map_err(broken)?;
        stdin.flush().map_err(broken)?;
        let mut left = tasks.len();
        loop {
            if stop.load(Ordering::Relaxed) {
                self.terminate();
                return Ok(());
            }
            match self.lines.recv_timeout(Duration::from_millis(100)) {
                Ok(l) if l.contains("\"round_done\"") => break,
                // not a result: a message that reached the driver's output
                Ok(l) if !l.starts_with('{') => eprintln!("{l}"),
                Ok(l) => {
                    let (run, outcome) = parse_result(&l)
                        .map_err(|e| BackendError::Run(format!("the Ray driver sent {l}: {e}")))?;
                    left = left.saturating_sub(1);
                    done(run, outcome);
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => {
                    let status = self.child.wait().ok();
                    return Err(BackendError::Run(format!(
                        "the Ray driver ended with {left} runs outstanding ({})",
                        status.map_or("no status".into(), |s| s.to_string())
                    )));
                }
            }
        }
        Ok(())
    }

    /// Ends the driver after its last round: its stdin closed, it shuts Ray down and exits;
    /// terminated if it has not within 20 s.
    fn end(&mut self) {
        self.stdin = None;
        if !self.wait_for(Duration::from_secs(20)) {
            self.terminate();
        }
    }

    /// Stops the driver now: SIGTERM (it cancels its Ray tasks and shuts Ray down), then
    /// SIGKILL if it has not gone within 10 s.
    fn terminate(&mut self) {
        self.stdin = None;
        #[cfg(unix)]
        // SAFETY: kill takes plain integers; the pid is our child's, not yet reaped
        unsafe {
            libc::kill(self.child.id() as libc::pid_t, libc::SIGTERM);
        }
        if !self.wait_for(Duration::from_secs(10)) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }

    /// Whether the driver exited within `limit`.
    fn wait_for(&mut self, limit: Duration) -> bool {
        let start = std::time::Instant::now();
        while start.elapsed() < limit {
            if let Ok(Some(_)) = self.child.try_wait() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        false
    }
}

impl Drop for RayDriver {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            self.end();
        }
        if let Some(dir) = &self.script_dir {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
}

impl Backend {
    /// The backend `spec` names (`local`, `ray`, `ray=HOST:PORT`), connected: a Ray driver is
    /// started and its cluster reached before any run. `ray` builds the driver's settings
    /// for the address.
    pub fn connect(
        spec: &str,
        threads: usize,
        ray: impl FnOnce(Option<String>) -> RaySettings,
    ) -> Result<Backend, BackendError> {
        let address = match spec.trim() {
            "local" => return Ok(Backend::Local { threads }),
            "ray" => None,
            other => match other.strip_prefix("ray=") {
                Some(a) if !a.trim().is_empty() => Some(a.trim().to_string()),
                _ => {
                    return Err(BackendError::Spec(format!(
                        "--backend `{other}`: expected local, ray or ray=HOST:PORT"
                    )))
                }
            },
        };
        Ok(Backend::Ray(RayDriver::start(&ray(address))?))
    }

    /// Runs `jobs`, calling `done` on this thread as each finishes (in the order they finish).
    /// Once `stop` is set no run starts and the unfinished ones are not passed to `done`.
    pub fn run(
        &mut self,
        jobs: Vec<Job>,
        stop: &AtomicBool,
        mut done: impl FnMut(usize, Outcome),
    ) -> Result<(), BackendError> {
        match self {
            Backend::Local { threads } => {
                let work: Vec<(usize, (Scenario, Option<PathBuf>))> = jobs
                    .into_iter()
                    .map(|j| (j.task.run, (j.scenario, j.task.trace_dir)))
                    .collect();
                run_pool_with(
                    work,
                    *threads,
                    stop,
                    |_, (s, dir), stop| run_scenario(s, dir.as_deref(), stop),
                    done,
                )
                .map_err(BackendError::Run)
            }
            Backend::Ray(driver) => {
                let tasks: Vec<Task> = jobs.into_iter().map(|j| j.task).collect();
                driver.round(&tasks, stop, &mut done)
            }
        }
    }

    /// How it runs, for the command's first line.
    pub fn describe(&self) -> String {
        match self {
            Backend::Local { threads } => {
                format!("{threads} thread{}", if *threads == 1 { "" } else { "s" })
            }
            Backend::Ray(d) => format!("Ray ({})", d.cluster),
        }
    }
}
