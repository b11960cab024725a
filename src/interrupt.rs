//! Interruption: Ctrl-C (SIGINT) or a cluster's SIGTERM stops every solve of
//! the process at its next iteration; the solve ends `user_stop` and its last
//! iterate is written like any result, so nothing is lost. A second signal
//! ends the process at once (exit status 130).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

fn flag() -> &'static Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| Arc::new(AtomicBool::new(false)))
}

/// Installs the handlers of SIGINT and SIGTERM (once per process).
pub fn install() -> std::io::Result<()> {
    static DONE: OnceLock<()> = OnceLock::new();
    if DONE.get().is_some() {
        return Ok(());
    }
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // Registered first, so it sees the flag as the previous signal left it.
        signal_hook::flag::register_conditional_shutdown(signal, 130, Arc::clone(flag()))?;
        signal_hook::flag::register(signal, Arc::clone(flag()))?;
    }
    let _ = DONE.set(());
    Ok(())
}

/// Whether a stop was asked for.
pub fn requested() -> bool {
    flag().load(Ordering::Relaxed)
}

/// An observer that stops the solve once a stop is asked for, and passes
/// every iteration on to `inner` until then.
pub struct Interruptible<'a> {
    /// The observer wrapped.
    pub inner: &'a mut dyn nlp::Observer,
}

impl nlp::Observer for Interruptible<'_> {
    fn on_iteration(&mut self, info: &nlp::IterInfo) -> std::ops::ControlFlow<()> {
        if requested() {
            return std::ops::ControlFlow::Break(());
        }
        self.inner.on_iteration(info)
    }
}
