//! Ctrl-C (SIGINT, and SIGTERM and SIGHUP as a farm sends them) during `sunshaft render`:
//! the user is told what was written, and the exit code is 130.
//!
//! Before the outputs are written, an interrupt ends the process at once: nothing was
//! written (every output goes to a temporary name first, and none exists yet). While an
//! output is being written, the interrupt waits for that write to finish (a file is never
//! left half-written, nor a temporary behind), and the run then stops and names what it kept.
//! One lock holds the phase, so a write never starts after the handler has decided to exit.

use indicatif::ProgressBar;
use std::sync::Mutex;

/// The exit code of an interrupted run (128 + SIGINT, as a shell reports it).
pub const EXIT_CODE: i32 = 130;

/// Where the run is.
enum Phase {
    /// Preparing or rendering: nothing is being written. The bars are cleared before the
    /// message, which says what earlier frames of a shot wrote (empty: nothing).
    Working { bars: Vec<ProgressBar>, kept: String },
    /// Writing outputs; `interrupted` is set by a signal that came meanwhile.
    Writing { interrupted: bool },
}

static PHASE: Mutex<Option<Phase>> = Mutex::new(None);

/// Outputs written while the run renders (a deep image streams to its temporary): on an
/// interrupt, their temporaries are removed before the process ends.
static STREAMING: Mutex<Vec<std::path::PathBuf>> = Mutex::new(Vec::new());

/// Registers an output whose temporary exists while rendering (see [`STREAMING`]).
pub fn remove_on_interrupt(path: std::path::PathBuf) {
    STREAMING.lock().unwrap_or_else(|e| e.into_inner()).push(path);
}

/// Removes this process's temporaries of the streaming outputs.
fn remove_streaming() {
    for p in STREAMING.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        sunshaft::output::atomic::remove_own_temporaries(p);
    }
}

/// Installs the handler for this run (once per process); `bars` are cleared on an interrupt.
pub fn install(bars: Vec<ProgressBar>) -> anyhow::Result<()> {
    working(bars, String::new());
    ctrlc::set_handler(|| {
        let mut phase = lock();
        match phase.as_mut() {
            Some(Phase::Writing { interrupted }) => *interrupted = true,
            Some(Phase::Working { bars, kept }) => {
                bars.iter().for_each(ProgressBar::finish_and_clear);
                remove_streaming();
                if kept.is_empty() {
                    eprintln!("sunshaft: interrupted: nothing written");
                } else {
                    eprintln!("sunshaft: interrupted: {kept}");
                }
                // The lock is held until the process ends: no write can begin.
                std::process::exit(EXIT_CODE);
            }
            None => std::process::exit(EXIT_CODE),
        }
    })
    .map_err(|e| anyhow::anyhow!("cannot install the Ctrl-C handler: {e}"))
}

/// Back to rendering (the next frame of a shot): an interrupt ends the run at once, saying
/// `kept` (what the earlier frames wrote).
pub fn working(bars: Vec<ProgressBar>, kept: String) {
    let mut phase = lock();
    if matches!(phase.as_ref(), Some(Phase::Writing { interrupted: true })) {
        // A signal came after the last write's check.
        bars.iter().for_each(ProgressBar::finish_and_clear);
        eprintln!("sunshaft: interrupted: {kept}");
        std::process::exit(EXIT_CODE);
    }
    *phase = Some(Phase::Working { bars, kept });
}

/// From now on the run writes its outputs: an interrupt waits for [`after_write`].
pub fn begin_writing() {
    *lock() = Some(Phase::Writing { interrupted: false });
}

/// After writing one output: if an interrupt came, stops the run, naming the files
/// `written` so far (complete) and those `skipped`.
pub fn after_write(written: &[String], skipped: &[String]) {
    if matches!(lock().as_ref(), Some(Phase::Writing { interrupted: true })) {
        let kept = written.join(" and ");
        let rest = if skipped.is_empty() { String::new() } else { format!("; not written: {}", skipped.join(", ")) };
        eprintln!("sunshaft: interrupted: wrote {kept} (complete){rest}");
        std::process::exit(EXIT_CODE);
    }
}

fn lock() -> std::sync::MutexGuard<'static, Option<Phase>> {
    // A poisoned lock only means a panic elsewhere; the phase is still meaningful.
    PHASE.lock().unwrap_or_else(|e| e.into_inner())
}
