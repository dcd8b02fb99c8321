//! SIGINT/SIGTERM → stop flag, so a run ends cleanly and the recorder flushes a complete
//! file. A second SIGINT or SIGTERM while the flag is already set terminates the process
//! (the usual "press Ctrl-C twice" escape hatch).

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use signal_hook::SigId;
use signal_hook::consts::{SIGINT, SIGTERM};

/// Registered handlers; dropping it unregisters them.
pub struct StopSignals {
    ids: Vec<SigId>,
}

impl Drop for StopSignals {
    fn drop(&mut self) {
        for id in self.ids.drain(..) {
            signal_hook::low_level::unregister(id);
        }
    }
}

/// Makes SIGINT and SIGTERM set `stop` (and a repeat of either exit with status 1).
pub fn install_stop_signals(stop: Arc<AtomicBool>) -> std::io::Result<StopSignals> {
    let mut ids = Vec::with_capacity(4);
    for sig in [SIGINT, SIGTERM] {
        // Registered first, so it sees the flag before this delivery sets it.
        ids.push(signal_hook::flag::register_conditional_shutdown(
            sig,
            1,
            Arc::clone(&stop),
        )?);
        ids.push(signal_hook::flag::register(sig, Arc::clone(&stop))?);
    }
    Ok(StopSignals { ids })
}
