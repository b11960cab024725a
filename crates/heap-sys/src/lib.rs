//! glibc's `malloc_trim`: returns the heap's free pages to the system, so
//! that the resident size before a solve holds only what is in use and
//! the solve's growth of it (the bench's `solve_rss_mib`) is its own.
//! Without it a solve reuses the pages an earlier one freed and appears to
//! need almost nothing (Ipopt on the consistent gait at N_t = 64, after
//! the SQP at N_t = 32: 0.39 MiB). Elsewhere than on Linux with glibc it
//! does nothing.

#[cfg(all(target_os = "linux", target_env = "gnu"))]
extern "C" {
    fn malloc_trim(pad: usize) -> i32;
}

/// Releases the heap's free memory; true where some was released.
pub fn trim() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: `malloc_trim` takes a byte count, reads no memory of the
        // caller's and only returns pages of chunks that are already free;
        // glibc locks each arena while it trims, so it may run while other
        // threads allocate.
        unsafe { malloc_trim(0) != 0 }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

#[cfg(test)]
mod tests {
    #[test]
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    fn freed_memory_is_returned() {
        // 64 MiB touched and freed in small blocks (below the mmap
        // threshold, so they stay on the heap until trimmed).
        let blocks: Vec<Vec<u8>> = (0..1024).map(|_| vec![1u8; 64 * 1024]).collect();
        let total: usize = blocks.iter().map(|b| b.len()).sum();
        assert_eq!(total, 64 << 20);
        drop(blocks);
        assert!(super::trim());
    }
}
