//! The memory a job will need, estimated before it allocates, against the memory this
//! process may use: a 16384² image needs ~60 GiB while it is computed, and must be refused
//! with a clear message (exit status 2), not found out by the allocator (SIGABRT).
//!
//! The limit is the smallest of what Linux says: the address-space and data-size resource
//! limits (`ulimit -v`, `ulimit -d`) less what the process already uses, the cgroup's
//! `memory.max` less its current use, and the system's available memory plus free swap.
//! Elsewhere (or when nothing can be read) there is no limit and no check.

use std::path::Path;

/// Bytes a pixel of a rendered image costs at the peak of `render` (the frame of f64
/// pixels, the G-buffer and kernel buffers, tone mapping, PNG/HDR/DF encodings, all alive
/// together). Measured ~190 on the CPU and ~270 on lavapipe (`tests/suite/bounded.rs`
/// checks that this bounds the measured growth on both); rounded up.
pub const IMAGE_BYTES_PER_PIXEL: u64 = 320;

/// Memory a run needs besides its pixels: the program, the scene, the GPU driver
/// (lavapipe maps ~200 MiB) and per-thread allocator arenas.
pub const BASE_BYTES: u64 = 256 << 20;

/// What a job may use and why: the bytes, and the limit that sets them.
#[derive(Clone, Debug, PartialEq)]
pub struct Available {
    /// Bytes the process may still allocate.
    pub bytes: u64,
    /// Which limit that is, for the message.
    pub source: &'static str,
}

/// A `/proc`-style "Key:   1234 kB" value in bytes.
fn kib_field(text: &str, key: &str) -> Option<u64> {
    text.lines()
        .find_map(|l| l.strip_prefix(key))
        .and_then(|rest| {
            rest.trim()
                .trim_end_matches("kB")
                .trim()
                .parse::<u64>()
                .ok()
        })
        .map(|k| k * 1024)
}

/// The soft limit of one row of `/proc/self/limits` (None when unlimited or unreadable).
fn soft_limit(limits: &str, name: &str) -> Option<u64> {
    let row = limits.lines().find(|l| l.starts_with(name))?;
    row[name.len()..].split_whitespace().next()?.parse().ok()
}

/// The memory this process may still use, or None when no limit is known.
pub fn available() -> Option<Available> {
    let read = |p: &str| std::fs::read_to_string(Path::new(p)).ok();
    let status = read("/proc/self/status").unwrap_or_default();
    let mut best: Option<Available> = None;
    let mut offer = |bytes: Option<u64>, source: &'static str| {
        if let Some(bytes) = bytes {
            if best.as_ref().is_none_or(|b| bytes < b.bytes) {
                best = Some(Available { bytes, source });
            }
        }
    };
    if let Some(limits) = read("/proc/self/limits") {
        offer(
            soft_limit(&limits, "Max address space")
                .map(|l| l.saturating_sub(kib_field(&status, "VmSize:").unwrap_or(0))),
            "the address-space limit (ulimit -v)",
        );
        offer(
            soft_limit(&limits, "Max data size")
                .map(|l| l.saturating_sub(kib_field(&status, "VmData:").unwrap_or(0))),
            "the data-size limit (ulimit -d)",
        );
    }
    let cgroup_max = read("/sys/fs/cgroup/memory.max").and_then(|t| t.trim().parse::<u64>().ok());
    let cgroup_now =
        read("/sys/fs/cgroup/memory.current").and_then(|t| t.trim().parse::<u64>().ok());
    offer(
        cgroup_max.map(|m| m.saturating_sub(cgroup_now.unwrap_or(0))),
        "the cgroup's memory.max",
    );
    if let Some(info) = read("/proc/meminfo") {
        offer(
            kib_field(&info, "MemAvailable:")
                .map(|a| a + kib_field(&info, "SwapFree:").unwrap_or(0)),
            "the system's available memory and swap",
        );
    }
    best
}

/// Bytes rendering a `width` × `height` image needs at its peak.
pub fn image_bytes(width: u32, height: u32) -> u64 {
    BASE_BYTES + IMAGE_BYTES_PER_PIXEL * width as u64 * height as u64
}

/// A size in binary units for messages ("3.9 GiB").
fn human(bytes: u64) -> String {
    let gib = bytes as f64 / (1u64 << 30) as f64;
    if gib >= 1.0 {
        format!("{gib:.1} GiB")
    } else {
        format!("{:.0} MiB", bytes as f64 / (1u64 << 20) as f64)
    }
}

/// Checks that a `width` × `height` image fits in the memory `available` leaves; the
/// message says what it needs, what there is and what to do.
pub fn check_image(width: u32, height: u32, available: Option<&Available>) -> Result<(), String> {
    let need = image_bytes(width, height);
    match available {
        Some(a) if need > a.bytes => Err(format!(
            "a {width} × {height} image needs about {} while it is computed ({IMAGE_BYTES_PER_PIXEL} bytes a pixel and {} besides), but this process may use about {} ({}): choose a smaller width and height",
            human(need),
            human(BASE_BYTES),
            human(a.bytes),
            a.source
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_proc_formats() {
        let limits = "Limit                     Soft Limit           Hard Limit           Units     \n\
                      Max data size             unlimited            unlimited            bytes     \n\
                      Max address space         4294967296           unlimited            bytes     \n";
        assert_eq!(soft_limit(limits, "Max address space"), Some(4 << 30));
        assert_eq!(soft_limit(limits, "Max data size"), None);
        assert_eq!(
            kib_field("VmSize:\t  123456 kB\n", "VmSize:"),
            Some(123456 * 1024)
        );
        assert_eq!(kib_field("VmSize:\t  123456 kB\n", "VmData:"), None);
    }

    #[test]
    fn refuses_only_what_does_not_fit() {
        let four = Available {
            bytes: 4 << 30,
            source: "test",
        };
        assert!(check_image(512, 512, Some(&four)).is_ok());
        assert!(check_image(16384, 16384, None).is_ok());
        let m = check_image(16384, 16384, Some(&four)).unwrap_err();
        assert!(
            m.contains("16384 × 16384") && m.contains("80.2 GiB") && m.contains("4.0 GiB"),
            "{m}"
        );
    }
}
