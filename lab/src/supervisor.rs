//! Starting, stopping and reading the real processes: the `tinker` binary re-executed as
//! `tinker sim` or `tinker controller`, with one command-line builder ([`Argv`]) for every
//! command that starts them, and their final reports read back as the typed structs they
//! printed ([`read_report`]) — a missing report is `None`, never a row of zeros.

use std::collections::BTreeMap;
use std::fmt::Display;
use std::io::Read;
use std::process::{Child, ChildStdout, Command, ExitStatus, Stdio};
use std::sync::Mutex;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::Context;
use serde::Serialize;
use serde::de::DeserializeOwned;

pub use tinker_controller::app::ControllerReport;
pub use tinker_sim::process::SimReport;
pub use tinker_sim::soccer::match_hook::SoccerReport;

/// How the simulator paces its steps, and how patient both processes are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pacing {
    /// Steps on the wall clock, applying the newest command.
    Realtime,
    /// Waits for each answer, with the processes' own timeouts: a silent peer is a fault (the
    /// fault drills and the recovery evaluation).
    Lockstep,
    /// Lockstep that waits out a loaded machine's stalls (1 s) instead of stepping past a late
    /// answer (the simulator's default 30 ms) or rejecting a state as stale (the controller's
    /// default 20 ms) — either changes the run. For runs that must replay exactly. Seen: two
    /// recordings of one 5 s run differed from tick 434 on a CI-like load.
    ExactLockstep,
}

impl Pacing {
    pub fn lockstep(self) -> bool {
        self != Pacing::Realtime
    }

    /// The name a report gives the mode.
    pub fn mode(self) -> &'static str {
        if self.lockstep() {
            "lockstep"
        } else {
            "realtime"
        }
    }
}

/// The command line of one child process, built flag by flag.
#[derive(Debug, Clone, PartialEq)]
pub struct Argv(Vec<String>);

impl Argv {
    /// `tinker sim` for `robot`, printing its JSON report.
    pub fn sim(robot: &str, pacing: Pacing, seconds: f64) -> Self {
        let argv = Self(vec!["sim".into()])
            .opt("--robot", robot)
            .flag(if pacing.lockstep() {
                "--lockstep"
            } else {
                "--realtime"
            })
            .opt("--seconds", seconds)
            .flag("--json");
        match pacing {
            Pacing::ExactLockstep => argv.opt("--answer-timeout", 1),
            _ => argv,
        }
    }

    /// `tinker controller` for `robot`, printing its JSON report.
    pub fn controller(robot: &str, pacing: Pacing) -> Self {
        let argv = Self(vec!["controller".into()])
            .opt("--robot", robot)
            .flag("--json");
        match pacing {
            Pacing::Realtime => argv,
            Pacing::Lockstep => argv.flag("--lockstep"),
            Pacing::ExactLockstep => argv.flag("--lockstep").opt("--max-state-age-ms", 1000),
        }
    }

    pub fn flag(mut self, flag: &str) -> Self {
        self.0.push(flag.into());
        self
    }

    pub fn flag_if(self, flag: &str, on: bool) -> Self {
        if on { self.flag(flag) } else { self }
    }

    pub fn opt(mut self, name: &str, value: impl Display) -> Self {
        self.0.extend([name.into(), value.to_string()]);
        self
    }

    pub fn opt_some<T: Display>(self, name: &str, value: Option<T>) -> Self {
        match value {
            Some(v) => self.opt(name, v),
            None => self,
        }
    }

    /// Flags given whole (e.g. [`crate::SimFiles::flags`]).
    pub fn args<S: Into<String>>(mut self, args: impl IntoIterator<Item = S>) -> Self {
        self.0.extend(args.into_iter().map(Into::into));
        self
    }

    pub fn as_slice(&self) -> &[String] {
        &self.0
    }

    /// Starts this binary with these arguments: stdin closed, stdout piped (the report),
    /// stderr as given.
    pub fn start(&self, stderr: Stdio) -> anyhow::Result<Child> {
        let mut command = self.command()?;
        command.stdin(Stdio::null()).stderr(stderr);
        start_reporting(command).with_context(|| format!("starting tinker {}", self.0.join(" ")))
    }

    /// This binary with these arguments, not started.
    pub fn command(&self) -> anyhow::Result<Command> {
        let exe = std::env::current_exe().context("locating the tinker binary")?;
        let mut command = Command::new(exe);
        command.args(&self.0);
        Ok(command)
    }
}

/// How a child ended: "ok", "exit code N", "killed by signal N".
pub fn describe(status: &ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    if status.success() {
        "ok".into()
    } else if let Some(sig) = status.signal() {
        format!("killed by signal {sig}")
    } else {
        format!("exit code {}", status.code().unwrap_or(-1))
    }
}

/// The exit code of a command whose child process died unexpectedly or left no report (1 is
/// every other error, 2 a bad command line).
pub const CHILD_FAILED_EXIT_CODE: u8 = 3;

/// A child process that ended in a way nobody asked for, or left no report: which one, how it
/// ended, and the last line it wrote on stderr (where that was kept).
#[derive(Debug, Clone, PartialEq, Serialize, thiserror::Error)]
#[error("the {which} {how}{}", last_words(.last_line))]
pub struct ChildFailed {
    /// "simulator", "controller 1", …
    pub which: String,
    /// "was killed by signal 9 (SIGKILL)", "exited with code 1", "left no report".
    pub how: String,
    pub last_line: Option<String>,
}

fn last_words(line: &Option<String>) -> String {
    line.as_ref()
        .map(|l| format!("; its last words: {l}"))
        .unwrap_or_default()
}

impl ChildFailed {
    /// A child that ended with `status` (not success) or, ending well, printed no report.
    pub fn ended(which: &str, status: &ExitStatus, last_line: Option<String>) -> Self {
        use std::os::unix::process::ExitStatusExt;
        let how = if let Some(sig) = status.signal() {
            format!("was killed by signal {sig} ({})", signal_name(sig))
        } else if status.success() {
            "ended without a report".into()
        } else {
            format!("exited with code {}", status.code().unwrap_or(-1))
        };
        Self {
            which: which.into(),
            how,
            last_line,
        }
    }
}

/// The usual name of a signal number.
pub fn signal_name(sig: i32) -> &'static str {
    match sig {
        libc::SIGHUP => "SIGHUP",
        libc::SIGINT => "SIGINT",
        libc::SIGQUIT => "SIGQUIT",
        libc::SIGILL => "SIGILL",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        libc::SIGKILL => "SIGKILL",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGPIPE => "SIGPIPE",
        libc::SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}

/// The last non-empty line of a child's stderr log, if it wrote one.
pub fn last_line_of(path: &std::path::Path) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    text.lines()
        .rev()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .map(str::to_string)
}

/// Sends `signal` to a child.
pub fn signal(child: &Child, signal: i32) {
    // SAFETY: plain kill(2) on our own child's pid.
    unsafe {
        libc::kill(child.id() as libc::pid_t, signal);
    }
}

/// Asks a child to stop (SIGTERM): it finishes its tick and prints its report.
pub fn terminate(child: &Child) {
    signal(child, libc::SIGTERM);
}

/// Readers of the reports of the children [`start_reporting`] started, by process id.
static REPORTS: Mutex<BTreeMap<u32, Reader>> = Mutex::new(BTreeMap::new());

type Reader = JoinHandle<std::io::Result<String>>;

fn reports() -> std::sync::MutexGuard<'static, BTreeMap<u32, Reader>> {
    REPORTS
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Starts `command` with its stdout piped to a thread that reads it to the end as it comes: a
/// report larger than the pipe's buffer (64 kB; an hour-long match's is more) must not block
/// the child while its supervisor waits for it to exit. [`read_report`] collects it.
pub fn start_reporting(mut command: Command) -> std::io::Result<Child> {
    let mut child = command.stdout(Stdio::piped()).spawn()?;
    if let Some(out) = child.stdout.take() {
        let reader = std::thread::spawn(move || read_all(out));
        reports().insert(child.id(), reader);
    }
    Ok(child)
}

/// Gives up a child's report (it was killed and its report is not wanted): its reader is let go
/// and ends when the child's stdout closes.
pub fn forget_report(child: &Child) {
    reports().remove(&child.id());
}

fn read_all(mut out: ChildStdout) -> std::io::Result<String> {
    let mut text = String::new();
    out.read_to_string(&mut text)?;
    Ok(text)
}

/// The report a child printed on stdout, read to its end: `None` if it printed nothing (it was
/// killed, or failed before reporting); an error naming `which` if it printed something that
/// is not a `T`.
pub fn read_report<T: DeserializeOwned>(
    child: &mut Child,
    which: &str,
) -> anyhow::Result<Option<T>> {
    let reader = reports().remove(&child.id());
    let text = match (reader, child.stdout.take()) {
        (Some(reader), _) => reader
            .join()
            .map_err(|_| anyhow::anyhow!("the reader of the {which}'s report panicked"))?,
        (None, Some(out)) => read_all(out),
        (None, None) => Ok(String::new()),
    }
    .with_context(|| format!("reading the {which}'s report"))?;
    let text = text.trim();
    if text.is_empty() {
        return Ok(None);
    }
    serde_json::from_str(text)
        .map(Some)
        .with_context(|| format!("the {which}'s report is not what it should print"))
}

/// Waits for a child to end (SIGTERM after `grace`), then reads its report; also how it ended.
pub fn finish<T: DeserializeOwned>(
    mut child: Child,
    grace: Duration,
    which: &str,
) -> anyhow::Result<(Option<T>, ExitStatus)> {
    let end = Instant::now() + grace;
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        if Instant::now() > end {
            terminate(&child);
            break child.wait()?;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Ok((read_report(&mut child, which)?, status))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_lockstep_makes_both_processes_patient() {
        let sim = Argv::sim("r", Pacing::ExactLockstep, 2.5);
        assert_eq!(
            sim.as_slice(),
            [
                "sim",
                "--robot",
                "r",
                "--lockstep",
                "--seconds",
                "2.5",
                "--json",
                "--answer-timeout",
                "1"
            ]
        );
        let ctl = Argv::controller("r", Pacing::ExactLockstep);
        assert_eq!(
            ctl.as_slice(),
            [
                "controller",
                "--robot",
                "r",
                "--json",
                "--lockstep",
                "--max-state-age-ms",
                "1000"
            ]
        );
        assert_eq!(
            Argv::controller("r", Pacing::Realtime).as_slice(),
            ["controller", "--robot", "r", "--json"]
        );
    }

    #[test]
    fn reports_parse_back_into_their_types() {
        let report = SimReport {
            steps: 7,
            nonfinite_commands: 2,
            ..SimReport::default()
        };
        let text = serde_json::to_string(&report).unwrap();
        let back: SimReport = serde_json::from_str(&text).unwrap();
        assert_eq!(back, report);
        // A report missing a figure is refused, not read as zero.
        let cut = text.replace("\"nonfinite_commands\":2,", "");
        assert!(serde_json::from_str::<SimReport>(&cut).is_err());
    }

    #[test]
    fn a_failed_child_is_named_with_how_it_ended_and_its_last_words() {
        use std::os::unix::process::ExitStatusExt;
        let killed = ChildFailed::ended("controller", &ExitStatus::from_raw(9), None);
        assert_eq!(
            killed.to_string(),
            "the controller was killed by signal 9 (SIGKILL)"
        );
        let failed = ChildFailed::ended(
            "simulator",
            &ExitStatus::from_raw(1 << 8),
            Some("error: cannot read policy x.onnx".into()),
        );
        assert_eq!(
            failed.to_string(),
            "the simulator exited with code 1; its last words: error: cannot read policy x.onnx"
        );
        let silent = ChildFailed::ended("simulator", &ExitStatus::from_raw(0), None);
        assert_eq!(silent.to_string(), "the simulator ended without a report");
    }

    /// A report larger than a pipe's buffer: the child exits without anyone waiting on its
    /// stdout, and the report arrives whole.
    #[test]
    fn a_report_larger_than_the_pipe_does_not_block_the_child() {
        let mut command = Command::new("sh");
        command.args([
            "-c",
            "printf '\"'; head -c 300000 /dev/zero | tr '\\0' a; printf '\"'",
        ]);
        let mut child = start_reporting(command).expect("sh starts");
        let end = Instant::now() + Duration::from_secs(20);
        let status = loop {
            if let Some(status) = child.try_wait().expect("try_wait") {
                break Some(status);
            }
            if Instant::now() > end {
                break None;
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        assert!(
            status.is_some_and(|s| s.success()),
            "the child did not exit: {status:?}"
        );
        let report: Option<String> = read_report(&mut child, "child").expect("a JSON string");
        assert_eq!(report.map(|r| r.len()), Some(300_000));
    }
}
