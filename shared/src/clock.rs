//! Time for the control loop: CLOCK_MONOTONIC nanoseconds, absolute-deadline sleeps, and the
//! real-time set-up (SCHED_FIFO, mlockall, CPU affinity) when the system permits it.

/// CLOCK_MONOTONIC now, ns. The same clock in every process on the machine, so message
/// timestamps from different processes subtract meaningfully.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC is always available on Linux.
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until CLOCK_MONOTONIC reaches `deadline_ns` (absolute: no drift from computation time).
pub fn sleep_until_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: valid timespec pointer; a null remainder is allowed with TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

/// Sleeps to `deadline_ns − spin_ns`, then spins to the deadline (sub-µs wake-up accuracy at the
/// cost of a busy core for `spin_ns`).
pub fn sleep_then_spin_until_ns(deadline_ns: u64, spin_ns: u64) {
    if spin_ns > 0 && deadline_ns > spin_ns {
        sleep_until_ns(deadline_ns - spin_ns);
        while monotonic_ns() < deadline_ns {
            std::hint::spin_loop();
        }
    } else {
        sleep_until_ns(deadline_ns);
    }
}

/// What the real-time set-up achieved; each step that failed says why.
#[derive(Debug, Clone, PartialEq)]
pub struct RealtimeSetup {
    pub sched_fifo: Result<i32, String>,
    pub mlockall: Result<(), String>,
    pub affinity: Result<usize, String>,
}

fn last_os_error() -> String {
    std::io::Error::last_os_error().to_string()
}

/// Requests SCHED_FIFO at `priority`, locks memory, and pins the calling thread to `cpu`.
/// Never fails: each refusal is reported for the caller to warn about, and the loop then runs
/// at normal priority.
pub fn setup_realtime(priority: i32, cpu: Option<usize>) -> RealtimeSetup {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: plain syscalls on the calling thread with valid arguments.
    let sched_fifo = if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } == 0 {
        Ok(priority)
    } else {
        Err(last_os_error())
    };
    let mlockall = if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
        Ok(())
    } else {
        Err(last_os_error())
    };
    let affinity = match cpu {
        None => Err("no CPU requested".to_string()),
        Some(c) => {
            // SAFETY: cpu_set_t is plain data; CPU_SET writes within it for c < CPU_SETSIZE.
            unsafe {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                if c >= libc::CPU_SETSIZE as usize {
                    Err(format!("CPU {c} out of range"))
                } else {
                    libc::CPU_SET(c, &mut set);
                    if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
                    {
                        Ok(c)
                    } else {
                        Err(last_os_error())
                    }
                }
            }
        }
    };
    RealtimeSetup {
        sched_fifo,
        mlockall,
        affinity,
    }
}
