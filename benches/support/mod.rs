//! Helpers shared by the whole-process benches: the children's CPU time and medians.

/// The CPU time (user + system) of the terminated children so far, s.
pub fn children_cpu_s() -> f64 {
    // SAFETY: getrusage writes the struct it is given; a zeroed rusage is a valid value.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: RUSAGE_CHILDREN is a valid `who`, `u` a valid pointer.
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) };
    let s = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    s(u.ru_utime) + s(u.ru_stime)
}

/// The median of `v` (sorted in place).
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The load average now, as `/proc/loadavg` gives it (1, 5, 15 min).
pub fn load_average() -> String {
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    load.split_whitespace().take(3).collect::<Vec<_>>().join(" ")
}

/// Runs per variant: `QUADSIM_BENCH_RUNS`, default 7.
pub fn runs() -> usize {
    std::env::var("QUADSIM_BENCH_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(7)
}

/// A scratch run folder of this bench process, named after `what`.
pub fn scratch(what: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("quadsim-bench-{what}-{}", std::process::id()))
}
