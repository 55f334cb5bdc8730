//! Background work below the simulation's and the window's priority: a thread's scheduling
//! priority lowered (its nice value), for the Rerun stream (`telemetry`) and the window's tune
//! (`workbench::background`).

/// The Rerun stream's niceness (and that of Rerun's threads it spawns): 10 weighs it about a
/// tenth of a normal thread when the cores are contended, and changes nothing when one is free.
/// Its work (about 3 % of a core at 1 kHz in real time) keeps up even so.
pub const STREAM: i32 = 10;

/// The window's tune: the lowest niceness, 19, weighs its runs about a seventieth of a normal
/// thread, so the simulation's real time and the window's frames go first and the tune takes
/// what they leave.
pub const BATCH: i32 = 19;

/// Lowers the calling thread's scheduling priority to `niceness`. On Linux the nice value is a
/// per-thread attribute (`setpriority(PRIO_PROCESS, 0, ..)` changes the calling thread only,
/// and threads it spawns inherit it); elsewhere this does nothing. A failure (a sandbox that
/// forbids it) leaves the priority as it was.
pub fn lower_thread_priority(niceness: i32) {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority takes plain integers and touches no memory of ours
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, 0, niceness as libc::c_int);
    }
    #[cfg(not(target_os = "linux"))]
    let _ = niceness;
}

/// The calling thread's nice value (Linux; elsewhere 0).
pub fn thread_niceness() -> i32 {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: getpriority takes plain integers; -1 is also a valid answer, errno unused
        unsafe { libc::getpriority(libc::PRIO_PROCESS, 0) }
    }
    #[cfg(not(target_os = "linux"))]
    0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A thread lowered to a niceness has it, and a thread it spawns inherits it (what the
    /// Rerun stream's and the tune's worker threads rely on); the caller's stays.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_lowered_thread_and_its_children_run_nicer() {
        let before = thread_niceness();
        let (mine, child) = std::thread::spawn(|| {
            lower_thread_priority(BATCH);
            let child = std::thread::spawn(thread_niceness).join().unwrap();
            (thread_niceness(), child)
        })
        .join()
        .unwrap();
        assert_eq!((mine, child), (BATCH, BATCH));
        assert_eq!(thread_niceness(), before);
    }
}
