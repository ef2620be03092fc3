//! Ctrl-C (SIGINT, and SIGTERM and SIGHUP as a farm sends them) during `sunshaft render`:
//! the user is told what was written, and the exit code is 128 + the signal's number, as a
//! shell reports it (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP), so that a farm's
//! wrapper sees which signal ended the task.
//!
//! Before the outputs are written, an interrupt ends the process at once: nothing was
//! written (every output goes to a temporary name first, and none exists yet). While an
//! output is being written, the interrupt waits for that write to finish (a file is never
//! left half-written, nor a temporary behind), and the run then stops and names what it kept.
//! One lock holds the phase, so a write never starts after the handler has decided to exit.

use indicatif::ProgressBar;
use std::sync::Mutex;

/// The signals that stop a run.
const SIGNALS: [i32; 3] = [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM, signal_hook::consts::SIGHUP];

/// The exit code of a run stopped by `signal`.
fn exit_code(signal: i32) -> i32 {
    128 + signal
}

/// The signal that stopped the run (0 until one comes).
static SIGNAL: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(0);

fn exit() -> ! {
    std::process::exit(exit_code(SIGNAL.load(std::sync::atomic::Ordering::SeqCst)))
}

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
/// The signals are taken by signal-hook's iterator, on a thread of its own: what the handler
/// does (locks, printing, exiting) runs there, not in the signal's context.
pub fn install(bars: Vec<ProgressBar>) -> anyhow::Result<()> {
    working(bars, String::new());
    let mut signals = signal_hook::iterator::Signals::new(SIGNALS)
        .map_err(|e| anyhow::anyhow!("cannot install the Ctrl-C handler: {e}"))?;
    std::thread::spawn(move || {
        for signal in signals.forever() {
            handle(signal);
        }
    });
    Ok(())
}

fn handle(signal: i32) {
    let mut phase = lock();
    // The first signal decides the exit code.
    let _ =
        SIGNAL.compare_exchange(0, signal, std::sync::atomic::Ordering::SeqCst, std::sync::atomic::Ordering::SeqCst);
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
            exit();
        }
        None => exit(),
    }
}

/// Back to rendering (the next frame of a shot): an interrupt ends the run at once, saying
/// `kept` (what the earlier frames wrote).
pub fn working(bars: Vec<ProgressBar>, kept: String) {
    let mut phase = lock();
    if matches!(phase.as_ref(), Some(Phase::Writing { interrupted: true })) {
        // A signal came after the last write's check.
        bars.iter().for_each(ProgressBar::finish_and_clear);
        eprintln!("sunshaft: interrupted: {kept}");
        exit();
    }
    *phase = Some(Phase::Working { bars, kept });
}

/// From now on the run writes its outputs: an interrupt waits for [`after_write`].
pub fn begin_writing() {
    let mut phase = lock();
    // Already writing (a deep file was just completed): keep a signal that came meanwhile.
    if !matches!(phase.as_ref(), Some(Phase::Writing { .. })) {
        *phase = Some(Phase::Writing { interrupted: false });
    }
}

/// After writing one output: if an interrupt came, stops the run, naming the files
/// `written` so far (complete) and those `skipped`.
pub fn after_write(written: &[String], skipped: &[String]) {
    after_write_as(written, skipped, "complete");
}

/// [`after_write`], the files `written` described as `what` ("complete", or "a draft" for
/// the preview loop's draft image).
pub fn after_write_as(written: &[String], skipped: &[String], what: &str) {
    if matches!(lock().as_ref(), Some(Phase::Writing { interrupted: true })) {
        let kept = written.join(" and ");
        let rest = if skipped.is_empty() { String::new() } else { format!("; not written: {}", skipped.join(", ")) };
        eprintln!("sunshaft: interrupted: wrote {kept} ({what}){rest}");
        exit();
    }
}

fn lock() -> std::sync::MutexGuard<'static, Option<Phase>> {
    // A poisoned lock only means a panic elsewhere; the phase is still meaningful.
    PHASE.lock().unwrap_or_else(|e| e.into_inner())
}
