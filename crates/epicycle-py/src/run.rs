//! Long analyses that Ctrl-C interrupts and that report their progress.
//!
//! The computation runs on a worker thread while the calling thread, without the GIL,
//! waits for it in steps of [`POLL`]; between steps it takes the GIL, checks for signals
//! (`KeyboardInterrupt` from Ctrl-C) and calls the `progress` callback with the fraction
//! done. On an interrupt (or an exception raised by the callback) the worker is told to
//! stop: an analysis with a progress hook in the core (the stability map, the simulation)
//! stops at its next step, one without (the resonances, the Campbell data) finishes on its
//! thread and its result is dropped. Either way the exception reaches the caller within
//! a poll step.

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

use pyo3::prelude::*;

/// How often the waiting thread checks for signals and reports progress.
const POLL: Duration = Duration::from_millis(50);

/// What the worker and the waiting thread share: the fraction done and the stop flag.
#[derive(Default)]
pub(crate) struct Ticker {
    /// The fraction done, as the bits of an `f64` in [0, 1].
    done: AtomicU64,
    /// Set when the caller gave up (Ctrl-C, or the callback raised).
    stop: AtomicBool,
}

/// The payload of the unwinding that stops a worker (never shown: `resume_unwind` does
/// not run the panic hook).
struct Stopped;

impl Ticker {
    /// Records the fraction done; stops the worker when the caller gave up. Called from
    /// the core's progress hooks (any thread).
    pub(crate) fn tick(&self, fraction: f64) {
        if self.stop.load(Ordering::Relaxed) {
            resume_unwind(Box::new(Stopped));
        }
        let f = if fraction.is_finite() {
            fraction.clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.done.store(f.to_bits(), Ordering::Relaxed);
    }

    fn fraction(&self) -> f64 {
        f64::from_bits(self.done.load(Ordering::Relaxed))
    }
}

/// Calls `progress(fraction)` if given.
fn report(py: Python<'_>, progress: Option<&Bound<'_, PyAny>>, fraction: f64) -> PyResult<()> {
    if let Some(p) = progress.filter(|p| !p.is_none()) {
        let _ = py;
        p.call1((fraction,))?;
    }
    Ok(())
}

/// Runs `work` on a worker thread (see the module's documentation): its result, or the
/// `KeyboardInterrupt` (or the callback's exception) that stopped the wait.
pub(crate) fn run<T: Send + 'static>(
    py: Python<'_>,
    progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce(&Ticker) -> T + Send + 'static,
) -> PyResult<T> {
    let ticker = Arc::new(Ticker::default());
    let (tx, rx) = mpsc::channel();
    let t = Arc::clone(&ticker);
    let spawned = std::thread::Builder::new()
        .name("epicycle-analysis".into())
        .spawn(move || {
            let r = catch_unwind(AssertUnwindSafe(|| work(&t)));
            match r {
                Ok(v) => {
                    let _ = tx.send(Ok(v));
                }
                Err(payload) if payload.is::<Stopped>() => {}
                Err(payload) => {
                    let msg = epicycle_core::error::panic_message(payload.as_ref())
                        .unwrap_or_else(|| "unknown cause".into());
                    let _ = tx.send(Err(msg));
                }
            }
        });
    if let Err(e) = spawned {
        return Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
            "cannot start the analysis thread: {e}"
        )));
    }
    report(py, progress, 0.0)?;
    let mut last = 0.0;
    let mut rx = rx;
    loop {
        let (back, got) = py.detach(move || {
            let got = rx.recv_timeout(POLL);
            (rx, got)
        });
        rx = back;
        match got {
            Ok(Ok(v)) => {
                report(py, progress, 1.0)?;
                return Ok(v);
            }
            Ok(Err(msg)) => {
                return Err(crate::AnalysisError::new_err(format!(
                    "the analysis failed unexpectedly (internal error, please report it): {msg}"
                )))
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(crate::AnalysisError::new_err(
                    "the analysis thread ended without a result (internal error, please report it)",
                ))
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                let step = py.check_signals().and_then(|()| {
                    let f = ticker.fraction();
                    if f > last {
                        last = f;
                        report(py, progress, f)?;
                    }
                    Ok(())
                });
                if let Err(e) = step {
                    ticker.stop.store(true, Ordering::Relaxed);
                    return Err(e);
                }
            }
        }
    }
}
