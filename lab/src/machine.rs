//! The machine a benchmark ran on, as every benchmark report records it: CPU model, cores,
//! kernel, virtualisation, clock source.

use serde::Serialize;

/// What the figures of a benchmark were measured on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Machine {
    pub cpu: String,
    pub cores: usize,
    pub kernel: String,
    pub kernel_version: String,
    pub virtualised: bool,
    pub clocksource: String,
}

fn read_file(path: &str) -> String {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .trim()
        .to_string()
}

impl Machine {
    /// This machine, from /proc and /sys ("unknown" or empty where they say nothing).
    pub fn this() -> Self {
        let cpuinfo = read_file("/proc/cpuinfo");
        let cpu = cpuinfo
            .lines()
            .find(|l| l.starts_with("model name"))
            .and_then(|l| l.split(':').nth(1))
            .unwrap_or("unknown")
            .trim()
            .to_string();
        Self {
            cpu,
            cores: std::thread::available_parallelism().map_or(0, |n| n.get()),
            kernel: read_file("/proc/sys/kernel/osrelease"),
            kernel_version: read_file("/proc/sys/kernel/version"),
            virtualised: cpuinfo.contains(" hypervisor"),
            clocksource: read_file(
                "/sys/devices/system/clocksource/clocksource0/current_clocksource",
            ),
        }
    }
}
