//! Where a calibration runs: on a thread of its own, one at a time (the
//! caller holds the only permit), at a lower priority than the pipeline and
//! the stream, and cancelled when its client goes away.
//!
//! A calibration solve is CPU work of up to seconds. On the runtime's two
//! async workers it would stall every WebSocket client; on the shared
//! blocking pool it would compete with the pipeline's thread at the same
//! priority. Here it runs at nice 10, so on a busy machine the scheduler
//! gives the pipeline the CPU first.
//!
//! When the client disconnects, hyper drops the request's future, and with
//! it the [`CancelOnDrop`] guard: the [`Cancel`] flag is set, the
//! [`Control`] stops at the next joint, and its result is dropped. The
//! permit is released only when the thread has stopped, so a second
//! calibration never runs beside the first.

use crate::api::{CalibrateRequest, CalibrateResponse, Cancel, Control};
use std::sync::Arc;
use tokio::sync::OwnedSemaphorePermit;

/// How much the calibration thread lowers its priority (nice).
const CALIBRATION_NICE: i32 = 10;

/// Why a calibration did not answer.
pub(crate) enum Failed {
    /// [`Control`] refused it (shown to the user, 422).
    Refused(String),
    /// The thread could not start or panicked (500).
    Crashed(String),
}

/// Sets the flag when dropped (the request's future is gone).
struct CancelOnDrop(Cancel);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.cancel();
    }
}

/// Runs `control`'s calibration of `request` on a thread of its own.
pub(crate) async fn calibrate(
    control: Arc<dyn Control>,
    request: CalibrateRequest,
    permit: OwnedSemaphorePermit,
) -> Result<CalibrateResponse, Failed> {
    let cancel = Cancel::new();
    let _on_drop = CancelOnDrop(cancel.clone());
    let (tx, rx) = tokio::sync::oneshot::channel();
    std::thread::Builder::new()
        .name("exoglove-calibrate".into())
        .spawn(move || {
            lower_priority();
            let result = control.calibrate_cancellable(request, &cancel);
            // Free before answering, so the client may start the next one
            // as soon as it has this answer.
            drop(permit);
            // The client is gone when this fails: the result is dropped.
            let _ = tx.send(result);
        })
        .map_err(|e| Failed::Crashed(format!("calibrate: cannot start its thread: {e}")))?;
    match rx.await {
        Ok(Ok(resp)) => Ok(resp),
        Ok(Err(message)) => Err(Failed::Refused(message)),
        Err(_) => Err(Failed::Crashed(
            "calibrate: the pipeline's handler failed (panicked)".into(),
        )),
    }
}

/// Lowers the calling thread's scheduling priority (Linux: `setpriority`
/// of the thread id applies to that thread only). Best effort: a failure
/// leaves it at the normal priority.
fn lower_priority() {
    #[cfg(target_os = "linux")]
    {
        let _ =
            rustix::process::setpriority_process(Some(rustix::thread::gettid()), CALIBRATION_NICE);
    }
    #[cfg(not(target_os = "linux"))]
    let _ = CALIBRATION_NICE;
}
