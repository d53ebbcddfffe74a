//! Signals: the first SIGINT, SIGTERM, SIGUSR1 or SIGHUP asks a run to stop with a checkpoint, a second ends the process.

/// SIGINT (Ctrl-C), SIGTERM, SIGUSR1 and SIGHUP: the first asks the run to stop at its next
/// sample boundary, with a checkpoint; a second ends the process at once, as the signal does
/// by default (the checkpoints already written are whole: each is written to a temporary
/// name, then renamed).
#[cfg(unix)]
pub(crate) fn handle_signals() {
    use granular_edmd::runner::stop::{Stop, request_stop_for, stop_requested};
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGUSR1};
    // A signal ignored when the program started stays ignored: SIGHUP under `nohup`, SIGINT
    // in a shell's background job.
    let handled = [SIGINT, SIGTERM, SIGUSR1, SIGHUP]
        .into_iter()
        .filter(|&s| !ignored(s));
    let Ok(mut signals) = signal_hook::iterator::Signals::new(handled) else {
        eprintln!("warning: signal handlers could not be installed: a signal ends a run at once");
        return;
    };
    std::thread::spawn(move || {
        for signal in signals.forever() {
            if stop_requested().is_some() {
                let _ = signal_hook::low_level::emulate_default_handler(signal);
                std::process::exit(128 + signal);
            }
            request_stop_for(match signal {
                SIGINT => Stop::Interrupt,
                SIGTERM => Stop::Terminate,
                SIGUSR1 => Stop::User1,
                _ => Stop::Hangup,
            });
        }
    });
}

/// Whether `signal` was ignored when the program started.
#[cfg(target_os = "linux")]
fn ignored(signal: i32) -> bool {
    // SAFETY: `sigaction` with no new action only reads the current one into `old`, a
    // zeroed plain C struct.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(signal, std::ptr::null(), &mut old) == 0
            && old.sa_sigaction == libc::SIG_IGN
    }
}

/// Elsewhere, every signal is taken as handled by default.
#[cfg(all(unix, not(target_os = "linux")))]
fn ignored(_signal: i32) -> bool {
    false
}

/// Without Unix signals, runs end as the platform ends them.
#[cfg(not(unix))]
pub(crate) fn handle_signals() {}
