//! SIGINT and SIGTERM: the first sets the cancel flag that the running simulation,
//! experiment or sweep checks after every step (`SolverOptions::cancel`), so it stops and
//! writes what it has computed; a second one of the same kind ends the process at once
//! (exit 130 or 143, what was written so far stays whole: outputs are renamed into place).
//! The exit code after an interruption is 128 + the signal number: 130 for SIGINT
//! (Ctrl-C), 143 for SIGTERM (docs/errors.md).

use signal_hook::consts::{SIGINT, SIGTERM};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

struct Flags {
    cancel: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
}

static FLAGS: OnceLock<Flags> = OnceLock::new();

fn flags() -> &'static Flags {
    FLAGS.get_or_init(|| Flags {
        cancel: Arc::new(AtomicBool::new(false)),
        signal: Arc::new(AtomicUsize::new(0)),
    })
}

/// Install the handlers (once, at start). A failure to install is not fatal: the tool
/// then ends on a signal as any process does.
pub fn install() {
    let f = flags();
    for sig in [SIGINT, SIGTERM] {
        let code = 128 + sig;
        // registered first: runs before the flag is set, so only a second signal exits
        let _ = signal_hook::flag::register_conditional_shutdown(sig, code, Arc::clone(&f.cancel));
        let _ = signal_hook::flag::register_usize(sig, Arc::clone(&f.signal), sig as usize);
        let _ = signal_hook::flag::register(sig, Arc::clone(&f.cancel));
    }
}

/// The flag to hand to the library (`SolverOptions::cancel`, `RunControl::cancel`,
/// `SweepRunOptions::cancel`).
pub fn cancel_flag() -> Arc<AtomicBool> {
    Arc::clone(&flags().cancel)
}

/// The signal caught, if any: (name, exit code).
pub fn caught() -> Option<(&'static str, u8)> {
    match flags().signal.load(Ordering::Relaxed) as i32 {
        0 => None,
        SIGINT => Some(("SIGINT", 130)),
        SIGTERM => Some(("SIGTERM", 143)),
        s => Some(("a signal", (128 + s).clamp(0, 255) as u8)),
    }
}
