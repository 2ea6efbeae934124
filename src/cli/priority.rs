//! A container's start-up priority (docs/fleet.md, "A restart at low priority"). A container
//! that starts among running ones creates its gearboxes' endpoints and digests every endpoint
//! of the domain while its peers digest its own: on a host it shares with them, that took the
//! cores their predictions needed. So `run --fleet` starts at a low CPU priority (the fleet
//! file's `start_nice`) and takes its priority back once every gearbox serves, or after
//! [`AT_MOST`] if the host is too busy to let it get there.
//!
//! Linux only. Raising a priority back needs CAP_SYS_NICE or an RLIMIT_NICE that allows it
//! (systemd's `LimitNICE=`); without either, the priority is left alone, since it could never
//! be raised back, and [`lower`] says why.

use std::time::Duration;

/// The longest a container stays at its start-up priority [s].
pub const AT_MOST: Duration = Duration::from_secs(10);

/// What [`lower`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StartPriority {
    /// This thread (and so every thread it starts from now on) runs at nice `to`, was `from`.
    Lowered { from: i32, to: i32 },
    /// Left alone, for the reason given.
    Unchanged(String),
}

impl StartPriority {
    /// The line the container says about it.
    pub fn describe(&self) -> String {
        match self {
            Self::Lowered { from, to } => format!(
                "start-up priority: nice {to} (from {from}) until every gearbox serves, {} s at most",
                AT_MOST.as_secs()
            ),
            Self::Unchanged(why) => format!("start-up priority: unchanged ({why})"),
        }
    }
}

/// Lowers the calling thread to nice `nice`, so that the threads it starts afterwards (the
/// runtime's, the DDS participant's, the worker pool's) start there too, if the priority could
/// be raised back again. Call it before any other thread is started. `nice` 0 changes nothing.
pub fn lower(nice: i32) -> StartPriority {
    if nice == 0 {
        return StartPriority::Unchanged("start_nice 0".into());
    }
    #[cfg(target_os = "linux")]
    {
        let tid = current_tid();
        let from = match nice_of(tid) {
            Ok(n) => n,
            Err(e) => return StartPriority::Unchanged(e),
        };
        if nice <= from {
            return StartPriority::Unchanged(format!("already at nice {from}"));
        }
        if let Err(why) = may_raise_to(from) {
            return StartPriority::Unchanged(why);
        }
        match set_nice(tid, nice) {
            Ok(()) => StartPriority::Lowered { from, to: nice },
            Err(e) => StartPriority::Unchanged(e),
        }
    }
    #[cfg(not(target_os = "linux"))]
    StartPriority::Unchanged("not on Linux".into())
}

/// Raises every thread of this process still at nice `to` back to `from`, but for the worker
/// pool's (named `worker`, which keep their own lower priority: `src/node/pool.rs`). Returns
/// how many threads it raised. Threads started meanwhile by a thread not yet raised are caught
/// by another pass.
pub fn restore(from: i32, to: i32) -> Result<usize, String> {
    #[cfg(target_os = "linux")]
    {
        let mut raised = 0;
        for _pass in 0..3 {
            let mut found = 0;
            for t in threads_of("self")? {
                if t.name == "worker" || t.nice != to {
                    continue;
                }
                set_nice(t.tid, from)?;
                found += 1;
            }
            raised += found;
            if found == 0 {
                break;
            }
        }
        Ok(raised)
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = (from, to);
        Ok(0)
    }
}

/// Takes the priority back once, at ready or after [`AT_MOST`], whichever comes first.
#[derive(Clone, Debug)]
pub struct Restore {
    lowered: Option<(i32, i32)>,
    done: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

impl Restore {
    /// For what [`lower`] did (nothing to do when it changed nothing).
    pub fn new(p: &StartPriority) -> Self {
        Self {
            lowered: match p {
                StartPriority::Lowered { from, to } => Some((*from, *to)),
                StartPriority::Unchanged(_) => None,
            },
            done: Default::default(),
        }
    }

    /// Raises the priority back now unless that was done already; `when` says why now.
    pub fn now(&self, when: &str) {
        let Some((from, to)) = self.lowered else {
            return;
        };
        if self.done.swap(true, std::sync::atomic::Ordering::SeqCst) {
            return;
        }
        match restore(from, to) {
            Ok(n) => super::out::tell!(
                "gearbox_monitor: priority back to nice {from} ({when}; {n} threads)"
            ),
            Err(e) => super::out::tell!("gearbox_monitor: priority not raised back: {e}"),
        }
    }
}

#[cfg(target_os = "linux")]
fn current_tid() -> libc::pid_t {
    // SAFETY: gettid has no arguments and cannot fail.
    unsafe { libc::syscall(libc::SYS_gettid) as libc::pid_t }
}

/// The nice value of thread `tid` of this process.
#[cfg(target_os = "linux")]
fn nice_of(tid: libc::pid_t) -> Result<i32, String> {
    nice_in(&format!("/proc/self/task/{tid}"))
}

/// The nice value in the `stat` of the task folder `task` (field 19).
#[cfg(target_os = "linux")]
fn nice_in(task: &str) -> Result<i32, String> {
    let path = format!("{task}/stat");
    let stat = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
    // The command name (field 2) is in parentheses and may hold spaces: count after its end.
    let after = stat.rfind(')').map(|i| &stat[i + 1..]).unwrap_or("");
    after
        .split_whitespace()
        .nth(16)
        .and_then(|f| f.parse().ok())
        .ok_or_else(|| format!("{path}: no nice value in `{}`", stat.trim_end()))
}

#[cfg(target_os = "linux")]
fn set_nice(tid: libc::pid_t, nice: i32) -> Result<(), String> {
    // SAFETY: setpriority on one thread of this process changes only its nice value.
    let rc = unsafe { libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, nice) };
    if rc == 0 {
        Ok(())
    } else {
        Err(format!(
            "setpriority(thread {tid}, nice {nice}): {}",
            std::io::Error::last_os_error()
        ))
    }
}

/// Whether this process may raise a thread's priority to nice `nice`: with CAP_SYS_NICE, or
/// an RLIMIT_NICE whose soft limit r allows nice values down to 20 − r.
#[cfg(target_os = "linux")]
fn may_raise_to(nice: i32) -> Result<(), String> {
    const CAP_SYS_NICE: u32 = 23;
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let cap_eff = status
        .lines()
        .find_map(|l| l.strip_prefix("CapEff:"))
        .and_then(|v| u64::from_str_radix(v.trim(), 16).ok())
        .unwrap_or(0);
    if cap_eff & (1 << CAP_SYS_NICE) != 0 {
        return Ok(());
    }
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes one rlimit into `lim`.
    let rc = unsafe { libc::getrlimit(libc::RLIMIT_NICE, &mut lim) };
    let floor = if rc == 0 {
        20 - (lim.rlim_cur.min(40) as i32)
    } else {
        20
    };
    if nice >= floor {
        Ok(())
    } else {
        Err(format!(
            "raising it back to nice {nice} needs CAP_SYS_NICE or RLIMIT_NICE ≥ {}",
            20 - nice
        ))
    }
}

/// A thread, as `/proc` shows it.
#[cfg(target_os = "linux")]
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Thread {
    pub tid: libc::pid_t,
    pub name: String,
    /// [-]
    pub nice: i32,
}

/// The threads of process `pid` (`"self"` for this one) that are still there when read.
#[cfg(target_os = "linux")]
pub fn threads_of(pid: &str) -> Result<Vec<Thread>, String> {
    let tasks = format!("/proc/{pid}/task");
    let dir = std::fs::read_dir(&tasks).map_err(|e| format!("{tasks}: {e}"))?;
    Ok(dir
        .filter_map(|e| {
            let tid: libc::pid_t = e.ok()?.file_name().to_str()?.parse().ok()?;
            let task = format!("{tasks}/{tid}");
            let name = std::fs::read_to_string(format!("{task}/comm")).ok()?;
            let nice = nice_in(&task).ok()?;
            Some(Thread {
                tid,
                name: name.trim_end().to_string(),
                nice,
            })
        })
        .collect())
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;
    use std::sync::{mpsc, Arc, Mutex};

    // A thread lowered at start starts its children at the same nice; `restore` raises them
    // back and leaves a thread named `worker` (the pool's) where it is. Without the right to
    // raise a priority again, nothing is lowered at all.
    #[test]
    fn a_lowered_start_is_raised_back_but_for_the_pools_threads() {
        std::thread::spawn(|| {
            let me = current_tid();
            let before = nice_of(me).unwrap();
            match lower(17) {
                StartPriority::Unchanged(why) => {
                    // An unprivileged run: nothing moved.
                    assert!(why.contains("CAP_SYS_NICE"), "{why}");
                    assert_eq!(nice_of(me), Ok(before));
                    return;
                }
                got => assert_eq!(
                    got,
                    StartPriority::Lowered {
                        from: before,
                        to: 17
                    }
                ),
            }
            assert_eq!(nice_of(me), Ok(17));
            let (stop, stopped) = mpsc::channel::<()>();
            let stopped = Arc::new(Mutex::new(stopped));
            let start = |name: &str| {
                let (tid_tx, tid_rx) = mpsc::channel();
                let stopped = stopped.clone();
                let handle = std::thread::Builder::new()
                    .name(name.into())
                    .spawn(move || {
                        tid_tx.send(current_tid()).unwrap();
                        let _ = stopped.lock().unwrap().recv();
                    })
                    .unwrap();
                (handle, tid_rx.recv().unwrap())
            };
            let (child, child_tid) = start("child");
            let (worker, worker_tid) = start("worker");
            assert_eq!(
                nice_of(child_tid),
                Ok(17),
                "a child starts at its parent's nice"
            );
            let raised = restore(before, 17).unwrap();
            assert_eq!(raised, 2, "this thread and its child");
            assert_eq!(nice_of(me), Ok(before));
            assert_eq!(nice_of(child_tid), Ok(before));
            assert_eq!(
                nice_of(worker_tid),
                Ok(17),
                "the pool's thread kept its nice"
            );
            drop(stop);
            child.join().unwrap();
            worker.join().unwrap();
        })
        .join()
        .unwrap();
    }

    #[test]
    fn a_start_nice_of_zero_changes_nothing() {
        assert_eq!(lower(0), StartPriority::Unchanged("start_nice 0".into()));
    }
}
