//! Steal time: how long the hypervisor ran something else while this machine's CPUs had work
//! (the 8th value of a `cpu` line of /proc/stat, in USER_HZ ticks, usually 10 ms: a coarse
//! count). On a VM it tells the deadlines the host made the loop miss from those the loop
//! missed itself.

use std::io;
use std::time::Duration;

/// Steal ticks of `cpu` (the `cpuN` line) or of all CPUs together (`None`: the `cpu` line),
/// from the text of /proc/stat. `None` when the line or its steal field is missing.
pub fn parse_steal_ticks(stat: &str, cpu: Option<usize>) -> Option<u64> {
    let label = cpu.map_or_else(|| "cpu".to_string(), |c| format!("cpu{c}"));
    let line = stat
        .lines()
        .find(|l| l.split_whitespace().next() == Some(label.as_str()))?;
    // label user nice system idle iowait irq softirq steal …
    line.split_whitespace().nth(8)?.parse().ok()
}

/// Steal time so far of `cpu` (or of all CPUs) since boot.
pub fn steal_time(cpu: Option<usize>) -> io::Result<Duration> {
    let stat = std::fs::read_to_string("/proc/stat")?;
    let ticks = parse_steal_ticks(&stat, cpu).ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            "/proc/stat has no steal field for that CPU",
        )
    })?;
    // SAFETY: sysconf takes a constant and returns a number.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    let hz = u64::try_from(hz).ok().filter(|&h| h > 0).unwrap_or(100);
    Ok(Duration::from_nanos(
        ticks.saturating_mul(1_000_000_000 / hz),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const STAT: &str = "cpu  1337667 0 111475 825465 5581 0 1246 136742 0 0\n\
                        cpu0 651314 0 52808 435077 1547 0 179 68281 0 0\n\
                        cpu1 686353 0 58667 390388 4034 0 1067 68461 0 0\n\
                        intr 1 2 3\n";

    #[test]
    fn steal_is_the_eighth_value_of_the_cpu_line() {
        assert_eq!(parse_steal_ticks(STAT, None), Some(136_742));
        assert_eq!(parse_steal_ticks(STAT, Some(1)), Some(68_461));
        assert_eq!(parse_steal_ticks(STAT, Some(2)), None);
        // A kernel too old for the field.
        assert_eq!(parse_steal_ticks("cpu  1 2 3 4 5 6 7\n", None), None);
    }

    #[test]
    fn this_machine_reports_steal_time() {
        // CPU 0 first: its count then can only be below the later total of all CPUs.
        let one = steal_time(Some(0)).unwrap();
        let all = steal_time(None).unwrap();
        assert!(one <= all, "{one:?} of CPU 0 exceeds {all:?} of all CPUs");
        // Against /proc/stat read by hand around the call: the steal count can only grow in
        // between, so the result lies in [before, after] (half a tick of rounding allowed).
        // `cpu` line: label user nice system idle iowait irq softirq steal (proc(5)).
        let ticks = || -> u128 {
            let stat = std::fs::read_to_string("/proc/stat").unwrap();
            let line = stat.lines().find(|l| l.starts_with("cpu ")).unwrap();
            line.split_whitespace().nth(8).unwrap().parse().unwrap()
        };
        // SAFETY: sysconf takes a constant and returns a number.
        let hz = u128::try_from(unsafe { libc::sysconf(libc::_SC_CLK_TCK) }).unwrap();
        let ns = |t: u128| t * 1_000_000_000 / hz;
        let before = ticks();
        let got = steal_time(None).unwrap().as_nanos();
        let after = ticks();
        let half_tick = ns(1) / 2;
        assert!(
            ns(before) <= got + half_tick && got <= ns(after) + half_tick,
            "steal_time {got} ns outside /proc/stat's [{}, {}] ns ({hz} ticks/s)",
            ns(before),
            ns(after)
        );
    }
}
