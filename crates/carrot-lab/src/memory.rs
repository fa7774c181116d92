//! What the machine says about its memory, for refusing work that cannot
//! fit before it starts (a finite horizon's policy, a generated model).

/// Memory the system says is available (`MemAvailable` of `/proc/meminfo`), if it says.
pub fn available_memory() -> Option<u128> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u128 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// A byte count in GiB, one decimal: `1.5 GiB`.
pub fn gib(b: u128) -> String {
    format!("{:.1} GiB", b as f64 / (1u128 << 30) as f64)
}
