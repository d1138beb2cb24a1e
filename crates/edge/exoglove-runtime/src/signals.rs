//! Ctrl-C, SIGTERM, SIGHUP and panics as one stop flag for a live run:
//! whichever way a run is ended, its pipelines see the flag, vent the
//! gloves and send Stop before the process leaves.
//!
//! SIGXFSZ (a write past the file-size limit, `ulimit -f`) would kill the
//! process by default, with no Stop and a recording cut mid-row; it is
//! handled instead, so that such a write fails with `EFBIG` and the
//! recording stops as on a full disk (the error names the file, the file
//! keeps its whole rows, the run vents, sends Stop and fails).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set by the panic hook: some thread panicked.
static PANICKED: AtomicBool = AtomicBool::new(false);

/// A stop flag set by Ctrl-C, SIGTERM or SIGHUP (the `ctrlc` crate's
/// `termination` feature), and by a panic in any thread (installed once per
/// process; later calls return the same flag). SIGXFSZ is handled too (see
/// the [module docs](self)): it does not set the flag, the failed write
/// ends the run.
pub fn stop_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let f = Arc::new(AtomicBool::new(false));
        let g = Arc::clone(&f);
        // If a handler is already installed, the signals keep their default meaning.
        let _ = ctrlc::set_handler(move || g.store(true, Ordering::Relaxed));
        // A write past the file-size limit then returns EFBIG, which the
        // writer reports, instead of the signal killing the process.
        #[cfg(unix)]
        let _ = signal_hook::flag::register(
            signal_hook::consts::SIGXFSZ,
            Arc::new(AtomicBool::new(false)),
        );
        // A panic anywhere (the dashboard's threads, the simulator's) ends
        // the run through the same path: the pipeline vents and sends Stop.
        // A panic on a pipeline's own thread unwinds past its session,
        // whose drop sends Stop.
        let h = Arc::clone(&f);
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            PANICKED.store(true, Ordering::Relaxed);
            h.store(true, Ordering::Relaxed);
            previous(info);
        }));
        f
    })
    .clone()
}

/// Whether a thread of this process panicked (the run then fails).
pub fn panicked() -> bool {
    PANICKED.load(Ordering::Relaxed)
}
