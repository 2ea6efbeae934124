//! Writing to the terminal without panicking. `println!` panics when stdout fails
//! ("failed printing to stdout": `replay … | head -c1`, `> /dev/full`), and so does `eprintln!` for a
//! node whose stderr reader went away. Here a failed write is remembered, not fatal: the work goes on
//! and its files are written; at the end [`finish`] turns a stdout failure other than a closed pipe
//! (whose reader wanted no more, as `head` does) into an error exit that says what failed. A failure
//! of stderr is ignored: there is nowhere left to say it.

use std::fmt;
use std::io::{self, Write};
use std::sync::Mutex;

/// The first stdout failure, if any.
static STDOUT_FAILURE: Mutex<Option<io::Error>> = Mutex::new(None);

/// Writes `args` to stdout (and flushes it when `flush`); a failure is remembered, and once stdout
/// has failed nothing more is written to it.
pub fn stdout(args: fmt::Arguments<'_>, flush: bool) {
    let mut failed = STDOUT_FAILURE.lock().unwrap_or_else(|e| e.into_inner());
    if failed.is_some() {
        return;
    }
    let mut out = io::stdout().lock();
    let r = out
        .write_fmt(args)
        .and_then(|()| if flush { out.flush() } else { Ok(()) });
    if let Err(e) = r {
        *failed = Some(e);
    }
}

/// Writes `args` to stderr; a failure is ignored.
pub fn stderr(args: fmt::Arguments<'_>) {
    let _ = io::stderr().lock().write_fmt(args);
}

/// What the process ends with: the stdout failure that should fail it (not a closed pipe), if any.
/// Flushes stdout first, since a full disk may only show there.
pub fn finish() -> Option<io::Error> {
    stdout(format_args!(""), true);
    let failed = STDOUT_FAILURE
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .take();
    failed.filter(|e| e.kind() != io::ErrorKind::BrokenPipe)
}

/// `println!` that never panics (see the module doc).
macro_rules! say {
    () => { $crate::cli::out::stdout(format_args!("\n"), false) };
    ($($t:tt)*) => { $crate::cli::out::stdout(format_args!("{}\n", format_args!($($t)*)), false) };
}

/// `print!` that never panics, flushed (a live status line).
macro_rules! say_inline {
    ($($t:tt)*) => { $crate::cli::out::stdout(format_args!($($t)*), true) };
}

/// `eprintln!` that never panics.
macro_rules! tell {
    ($($t:tt)*) => { $crate::cli::out::stderr(format_args!("{}\n", format_args!($($t)*))) };
}

pub(crate) use {say, say_inline, tell};
