//! How much memory this process may still take: the kernel's MemAvailable, lowered by the
//! limits of the control groups it runs in (version 1 or 2), as Slurm and containers set them.
//! None where the system says nothing (not Linux).

use std::path::{Path, PathBuf};

/// Bytes this process may still allocate, or None where the system does not say.
pub(crate) fn available() -> Option<u64> {
    let mem = mem_available()?;
    Some(cgroup_headroom().map_or(mem, |c| c.min(mem)))
}

/// MemAvailable of /proc/meminfo, in bytes.
fn mem_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kb = text.lines().find_map(|l| l.strip_prefix("MemAvailable:"))?;
    let kb: u64 = kb.trim().strip_suffix("kB")?.trim().parse().ok()?;
    Some(kb.saturating_mul(1024))
}

/// The least room left under the memory limit of this process's control group and of each of
/// its parents.
fn cgroup_headroom() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let mut least: Option<u64> = None;
    for line in text.lines() {
        let mut parts = line.splitn(3, ':');
        let (Some(_), Some(controllers), Some(path)) = (parts.next(), parts.next(), parts.next())
        else {
            continue;
        };
        let (root, files) = match controllers {
            "" => ("/sys/fs/cgroup", ("memory.max", "memory.current")),
            c if c.split(',').any(|c| c == "memory") => (
                "/sys/fs/cgroup/memory",
                ("memory.limit_in_bytes", "memory.usage_in_bytes"),
            ),
            _ => continue,
        };
        let root = Path::new(root);
        let mut dir: PathBuf = root.join(path.trim_start_matches('/'));
        while dir.starts_with(root) {
            if let Some(h) = headroom(&dir, files) {
                least = Some(least.map_or(h, |l| l.min(h)));
            }
            if !dir.pop() {
                break;
            }
        }
    }
    least
}

/// Limit less usage in the control group `dir`, if it has a limit.
fn headroom(dir: &Path, (limit, usage): (&str, &str)) -> Option<u64> {
    let read = |f: &str| -> Option<u64> {
        let text = std::fs::read_to_string(dir.join(f)).ok()?;
        text.trim().parse().ok()
    };
    Some(read(limit)?.saturating_sub(read(usage).unwrap_or(0)))
}

#[cfg(test)]
mod tests {
    #[test]
    fn linux_says_how_much_memory_is_left() {
        if cfg!(target_os = "linux") {
            assert!(super::available().is_some_and(|b| b > 0));
        }
    }
}
