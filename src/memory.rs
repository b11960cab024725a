//! The process's peak resident memory, for the bench's memory figures.
//! Linux only (`VmHWM` in `/proc/self/status`, reset through
//! `/proc/self/clear_refs`); elsewhere nothing is measured. The figure is
//! the whole process's: solves running at the same time share it.

use std::fs;

/// Resets the peak to the current resident size; false where that is not
/// possible (then [`peak_mib`] reports the peak since the process started).
pub fn reset_peak() -> bool {
    fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// The peak resident memory (MiB) since the last [`reset_peak`].
pub fn peak_mib() -> Option<f64> {
    status_mib("VmHWM:")
}

/// The resident memory now (MiB).
pub fn resident_mib() -> Option<f64> {
    status_mib("VmRSS:")
}

fn status_mib(key: &str) -> Option<f64> {
    let status = fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(key))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(target_os = "linux")]
    fn the_peak_sees_a_large_allocation() {
        reset_peak();
        let before = peak_mib().expect("VmHWM on Linux");
        let block = vec![1u8; 64 << 20];
        std::hint::black_box(&block);
        let after = peak_mib().unwrap();
        assert!(after >= before + 60.0, "{before} MiB -> {after} MiB");
    }
}
