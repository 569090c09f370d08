//! Background work yields the CPU to answering.
//!
//! Tree rebuilds and map-image renders run on tokio's blocking pool while
//! the node answers feasibility calls on its own thread. On a machine whose
//! cores are all busy (two cores, outcomes streaming in, a robot's other
//! nodes), a rebuild that runs at the service's priority delays answers by
//! up to its own length; under a real-time policy (the node started with
//! `chrt -f`, as a robot's control stack often is) it holds a core until it
//! finishes. So a pool thread, before background work, leaves any real-time
//! policy for `SCHED_BATCH` at nice [`BACKGROUND_NICE`]: the scheduler then
//! runs it on what the answering threads leave, and still runs it.

/// Nice value of background work: a tenth of the CPU share of nice 0 under
/// contention, so rebuilds keep up but never crowd out an answer.
pub const BACKGROUND_NICE: i32 = 10;

/// Moves the calling thread to background priority (see the module). Failure
/// is harmless — the work runs at the thread's old priority — and is logged
/// once per thread.
pub fn enter() {
    thread_local! {
        static DONE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    }
    if DONE.with(|d| d.replace(true)) {
        return;
    }
    if let Err(e) = lower_current_thread() {
        log::warn!("cannot lower the priority of a background thread: {e}");
    }
}

#[cfg(target_os = "linux")]
fn lower_current_thread() -> std::io::Result<()> {
    // SAFETY: plain system calls on the calling thread (tid 0 / pid 0 name
    // it), with a parameter struct that lives across the call.
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        if libc::sched_setscheduler(0, libc::SCHED_BATCH, &param) != 0 {
            return Err(std::io::Error::last_os_error());
        }
        let tid = libc::gettid() as libc::id_t;
        if libc::setpriority(libc::PRIO_PROCESS, tid, BACKGROUND_NICE) != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

#[cfg(not(target_os = "linux"))]
fn lower_current_thread() -> std::io::Result<()> {
    Ok(())
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    #[test]
    fn a_background_thread_runs_batch_at_nice_10_and_others_do_not() {
        let inside = std::thread::spawn(|| {
            enter();
            enter();
            // SAFETY: queries of the calling thread.
            unsafe {
                (
                    libc::sched_getscheduler(0),
                    libc::getpriority(libc::PRIO_PROCESS, libc::gettid() as libc::id_t),
                )
            }
        })
        .join()
        .unwrap();
        assert_eq!(inside, (libc::SCHED_BATCH, BACKGROUND_NICE));
        // SAFETY: as above.
        let here = unsafe { libc::sched_getscheduler(0) };
        assert_ne!(here, libc::SCHED_BATCH);
    }
}
