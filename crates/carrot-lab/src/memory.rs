//! What the machine says about its memory, for refusing work that cannot
//! fit before it starts (a finite horizon's policy, a generated model, a
//! model's pairs): the least of what the system has available
//! (`MemAvailable`), what the address-space limit leaves (`ulimit -v`,
//! `prlimit --as`: the limit less the process's size) and what the memory
//! cgroup leaves (its limit less its usage, cgroup v2 or v1).

use std::path::{Path, PathBuf};

/// Memory the process may still use, if anything says: the least of
/// `MemAvailable`, the address space left under `RLIMIT_AS`, and the room
/// left in the process's memory cgroup.
pub fn available_memory() -> Option<u128> {
    let read = |p: &str| std::fs::read_to_string(p).ok();
    let system = read("/proc/meminfo").as_deref().and_then(mem_available);
    let address_space = match (read("/proc/self/limits"), read("/proc/self/status")) {
        (Some(limits), Some(status)) => address_space_left(&limits, &status),
        _ => None,
    };
    let cgroup = read("/proc/self/cgroup").as_deref().and_then(|c| cgroup_left(c, Path::new("/sys/fs/cgroup")));
    [system, address_space, cgroup].into_iter().flatten().min()
}

/// `MemAvailable` of a `/proc/meminfo` text, in bytes.
fn mem_available(meminfo: &str) -> Option<u128> {
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u128 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The address space left under the soft `Max address space` of a
/// `/proc/self/limits` text, less the `VmSize` of a `/proc/self/status`
/// text; `None` when unlimited.
fn address_space_left(limits: &str, status: &str) -> Option<u128> {
    let line = limits.lines().find(|l| l.starts_with("Max address space"))?;
    let soft: u128 = line["Max address space".len()..].split_whitespace().next()?.parse().ok()?;
    let size_kb: u128 = status
        .lines()
        .find(|l| l.starts_with("VmSize:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    Some(soft.saturating_sub(size_kb * 1024))
}

/// A limit this large is no limit (cgroup v1 writes 2^63 rounded to a page).
const NO_LIMIT: u128 = 1 << 60;

/// The room left in the memory cgroup of a `/proc/self/cgroup` text, with
/// the cgroup file systems mounted under `root`: v2's `memory.max` less
/// `memory.current`, or v1's `memory.limit_in_bytes` less
/// `memory.usage_in_bytes`. The process's own group is looked for first,
/// then the root of the mount (inside a container, the container's group).
fn cgroup_left(cgroup: &str, root: &Path) -> Option<u128> {
    let number = |p: PathBuf| -> Option<u128> { std::fs::read_to_string(p).ok()?.trim().parse().ok() };
    let left = |dir: PathBuf, limit: &str, usage: &str| -> Option<u128> {
        let max = number(dir.join(limit))?;
        (max < NO_LIMIT).then(|| max.saturating_sub(number(dir.join(usage)).unwrap_or(0)))
    };
    for line in cgroup.lines() {
        let mut parts = line.splitn(3, ':');
        let (Some(_), Some(controllers), Some(path)) = (parts.next(), parts.next(), parts.next()) else { continue };
        let rel = path.trim_start_matches('/');
        let found = if controllers.is_empty() {
            // cgroup v2
            left(root.join(rel), "memory.max", "memory.current")
                .or_else(|| left(root.to_path_buf(), "memory.max", "memory.current"))
        } else if controllers.split(',').any(|c| c == "memory") {
            let base = root.join("memory");
            left(base.join(rel), "memory.limit_in_bytes", "memory.usage_in_bytes")
                .or_else(|| left(base, "memory.limit_in_bytes", "memory.usage_in_bytes"))
        } else {
            None
        };
        if found.is_some() {
            return found;
        }
    }
    None
}

/// A byte count in GiB, one decimal: `1.5 GiB`.
pub fn gib(b: u128) -> String {
    format!("{:.1} GiB", b as f64 / (1u128 << 30) as f64)
}

/// Tell the core how much memory the process may use
/// ([`carrot_core::limits::set_memory_budget`]), so that a model too large
/// for it is refused before anything is sized: what [`available_memory`]
/// says, if anything.
pub fn set_core_budget() {
    if let Some(have) = available_memory() {
        carrot_core::limits::set_memory_budget(u64::try_from(have).unwrap_or(u64::MAX));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_address_space_limit_counts_as_the_process_size_less() {
        let limits = "Limit                     Soft Limit           Hard Limit           Units     \n\
                      Max address space         2000000000           unlimited            bytes     \n";
        assert_eq!(address_space_left(limits, "VmSize:\t  100 kB\n"), Some(2_000_000_000 - 102_400));
        let unlimited = "Max address space         unlimited            unlimited            bytes     \n";
        assert_eq!(address_space_left(unlimited, "VmSize:\t  100 kB\n"), None);
        assert_eq!(mem_available("MemTotal: 10 kB\nMemAvailable:    2 kB\n"), Some(2048));
    }

    #[test]
    fn the_cgroup_limit_counts_in_v2_and_v1() {
        let d = tempfile::tempdir().unwrap();
        let g = d.path().join("box");
        std::fs::create_dir_all(&g).unwrap();
        std::fs::write(g.join("memory.max"), "1000000\n").unwrap();
        std::fs::write(g.join("memory.current"), "250000\n").unwrap();
        assert_eq!(cgroup_left("0::/box\n", d.path()), Some(750_000));
        std::fs::write(g.join("memory.max"), "max\n").unwrap();
        assert_eq!(cgroup_left("0::/box\n", d.path()), None);
        // v1, the group not mounted under its own path (a container): the mount's root
        let m = d.path().join("memory");
        std::fs::create_dir_all(&m).unwrap();
        std::fs::write(m.join("memory.limit_in_bytes"), "4096\n").unwrap();
        std::fs::write(m.join("memory.usage_in_bytes"), "1024\n").unwrap();
        assert_eq!(cgroup_left("4:memory:/elsewhere/x\n1:cpu:/\n", d.path()), Some(3072));
        std::fs::write(m.join("memory.limit_in_bytes"), "9223372036854771712\n").unwrap();
        assert_eq!(cgroup_left("4:memory:/elsewhere/x\n", d.path()), None);
    }
}
