//! The process's peak resident memory, for the bench's memory figures.
//! Linux only (`VmHWM` in `/proc/self/status`, reset through
//! `/proc/self/clear_refs`); elsewhere nothing is measured. The figure is
//! the whole process's: solves running at the same time share it.

use std::fs;

/// Returns the heap's free pages to the system ([`heap_sys::trim`]), then
/// resets the peak to the current resident size; false where the reset is
/// not possible (then [`peak_mib`] reports the peak since the process
/// started).
pub fn reset_peak() -> bool {
    heap_sys::trim();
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

/// The memory this machine has available now (MiB): `MemAvailable` in
/// `/proc/meminfo`; `None` elsewhere.
pub fn available_mib() -> Option<f64> {
    let info = fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Bytes per interval and per `(2 N_d + N_c)²`, the size of an interval's
/// block of the Jacobian and Hessian. Measured as the whole process's peak
/// with Ipopt at N_t = 8192 (`bench --backend ipopt --grid 8192`): the
/// consistent gait (2 N_d + N_c = 12) 420 MiB, 373 bytes; the sagittal arm
/// (6) 71 MiB, 252 bytes. 400 covers both.
const BYTES_PER_INTERVAL_BLOCK: f64 = 400.0;

/// The bytes each interval of a grid with `nd` coordinates and `nc`
/// controls is estimated to need, solver included.
pub fn bytes_per_interval(nd: usize, nc: usize) -> f64 {
    BYTES_PER_INTERVAL_BLOCK * ((2 * nd + nc) as f64).powi(2)
}

/// The memory a solve on `nt` intervals is estimated to need (MiB): 64 MiB
/// for the process plus [`bytes_per_interval`] for each.
pub fn estimate_mib(nt: usize, nd: usize, nc: usize) -> f64 {
    64.0 + bytes_per_interval(nd, nc) * nt as f64 / (1024.0 * 1024.0)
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
    fn the_estimate_covers_the_measured_peaks_and_grows_linearly() {
        // The measured peaks at N_t = 8192 (see BYTES_PER_INTERVAL_BLOCK).
        assert!(estimate_mib(8192, 4, 4) >= 420.0);
        assert!(estimate_mib(8192, 2, 2) >= 71.0);
        let (a, b) = (
            estimate_mib(1000, 2, 2) - 64.0,
            estimate_mib(2000, 2, 2) - 64.0,
        );
        assert!((b / a - 2.0).abs() < 1e-12);
    }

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
