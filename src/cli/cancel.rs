//! Ctrl-C: one handler for the process, one flag that every long command polls.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// The process's Ctrl-C flag, cleared: the handler is installed on the first call (a process
/// can have only one), and every later call hands out the same flag.
pub fn flag() -> Arc<AtomicBool> {
    let flag = FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        if let Err(e) = ctrlc::set_handler(move || f.store(true, Ordering::Relaxed)) {
            // Without a handler Ctrl-C still ends the process (no cleanup): say so once.
            eprintln!(
                "warning: cannot handle Ctrl-C ({e}); an interrupted run may leave a temporary file"
            );
        }
        flag
    });
    flag.store(false, Ordering::Relaxed);
    flag.clone()
}
