use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

#[test]
fn sigterm_and_sigint_set_the_stop_flag() {
    let stop = Arc::new(AtomicBool::new(false));
    let handlers = hydrohil_rt::install_stop_signals(stop.clone()).unwrap();
    unsafe { libc::raise(libc::SIGTERM) };
    assert!(stop.load(Ordering::SeqCst));
    stop.store(false, Ordering::SeqCst);
    unsafe { libc::raise(libc::SIGINT) };
    assert!(stop.load(Ordering::SeqCst));
    drop(handlers);
}
