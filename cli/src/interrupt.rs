//! Ctrl-C (SIGINT) and SIGTERM during `run` and `sweep`: the first one stops the run at its
//! next step — what was recorded is written, `summary.json` says `"status": "interrupted"` with
//! the time reached, and the program exits with 128 + the signal's number (130, 143). A second
//! one exits at once with that code.
//!
//! The handlers only store into atomics (`signal-hook`); the step loops read the flag.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

use miette::miette;
use signal_hook::consts::{SIGINT, SIGTERM};

/// Set by the first SIGINT or SIGTERM.
fn stop() -> &'static Arc<AtomicBool> {
    static STOP: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    STOP.get_or_init(|| Arc::new(AtomicBool::new(false)))
}

/// The number of the last signal received (0: none).
fn signal() -> &'static Arc<AtomicUsize> {
    static SIGNAL: OnceLock<Arc<AtomicUsize>> = OnceLock::new();
    SIGNAL.get_or_init(|| Arc::new(AtomicUsize::new(0)))
}

/// Catches SIGINT and SIGTERM from now on (once per process).
pub fn install() -> miette::Result<()> {
    static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();
    INSTALLED
        .get_or_init(|| {
            let register = |sig: i32| -> std::io::Result<()> {
                // The order matters: the shutdown is armed only by an earlier signal.
                signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, stop().clone())?;
                signal_hook::flag::register_usize(sig, signal().clone(), sig as usize)?;
                signal_hook::flag::register(sig, stop().clone())?;
                Ok(())
            };
            register(SIGINT)
                .and_then(|_| register(SIGTERM))
                .map_err(|e| e.to_string())
        })
        .clone()
        .map_err(|e| miette!("cannot catch Ctrl-C and SIGTERM: {e}"))
}

/// The flag the step loops check: true once a signal arrived.
pub fn flag() -> Arc<AtomicBool> {
    stop().clone()
}

/// True once SIGINT or SIGTERM arrived.
pub fn requested() -> bool {
    stop().load(Ordering::SeqCst)
}

/// The name of the signal that stopped the run (`SIGINT`, `SIGTERM`), if one did.
pub fn signal_name() -> Option<&'static str> {
    match signal().load(Ordering::SeqCst) as i32 {
        SIGINT => Some("SIGINT"),
        SIGTERM => Some("SIGTERM"),
        _ => None,
    }
}

/// The exit code after a signal: 128 + its number (130 for SIGINT, 143 for SIGTERM).
pub fn exit_code() -> Option<u8> {
    match signal().load(Ordering::SeqCst) as i32 {
        0 => None,
        sig => u8::try_from(128 + sig).ok(),
    }
}
