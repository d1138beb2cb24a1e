//! Ctrl-C as a stop flag for the live commands.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A stop flag set by Ctrl-C (once per process).
pub fn ctrl_c_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let f = Arc::new(AtomicBool::new(false));
        let g = Arc::clone(&f);
        // If a handler is already installed, Ctrl-C keeps its default meaning.
        let _ = ctrlc::set_handler(move || g.store(true, Ordering::Relaxed));
        f
    })
    .clone()
}
