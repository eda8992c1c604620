//! Starting, stopping and reading the real processes: the `tinker` binary re-executed as
//! `tinker sim` or `tinker controller`, with one command-line builder ([`Argv`]) for every
//! command that starts them, and their final reports read back as the typed structs they
//! printed ([`read_report`]) — a missing report is `None`, never a row of zeros.

use std::fmt::Display;
use std::io::Read;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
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
        self.command()?
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(stderr)
            .spawn()
            .with_context(|| format!("starting tinker {}", self.0.join(" ")))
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

/// The report a child printed on stdout, read to its end: `None` if it printed nothing (it was
/// killed, or failed before reporting); an error naming `which` if it printed something that
/// is not a `T`.
pub fn read_report<T: DeserializeOwned>(
    child: &mut Child,
    which: &str,
) -> anyhow::Result<Option<T>> {
    let mut text = String::new();
    if let Some(out) = child.stdout.as_mut() {
        out.read_to_string(&mut text)
            .with_context(|| format!("reading the {which}'s report"))?;
    }
    let text = text.trim();
    if text.is_empty() {
        return Ok(None);
    }
    serde_json::from_str(text)
        .map(Some)
        .with_context(|| format!("the {which}'s report is not what it should print"))
}

/// Waits for a child to end (SIGTERM after `grace`), then reads its report.
pub fn finish<T: DeserializeOwned>(
    mut child: Child,
    grace: Duration,
    which: &str,
) -> anyhow::Result<Option<T>> {
    let end = Instant::now() + grace;
    loop {
        if child.try_wait()?.is_some() {
            break;
        }
        if Instant::now() > end {
            terminate(&child);
            let _ = child.wait();
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    read_report(&mut child, which)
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
}
