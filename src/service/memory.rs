//! Memory of a long-running server: glibc's allocator told to hand freed memory back to the
//! operating system, so that the resident set follows the live heap instead of its high-water mark.
//!
//! By default glibc raises its mmap threshold each time a large block is freed, so later image
//! buffers and JSON bodies of that size come from its heaps, and it keeps up to eight heaps per
//! core; blocks freed in the middle of a heap are never returned, and a server's resident set
//! climbs under a steady mix of requests with nothing leaked. With a fixed threshold and at most two
//! heaps it stays flat (BENCHMARKS.md, "Soak"). The threshold is 4 MiB rather than glibc's initial
//! 128 KiB, so that image buffers and a plan's JSON come from the heaps instead of being mapped,
//! faulted in and unmapped on every request; only the rare huge buffers are mapped. A fixed mmap
//! threshold also freezes glibc's trim threshold at 128 KiB, which would hand each request's freed
//! buffers at the top of a heap back to the system for the next request to fault in again, so the
//! trim threshold is 4 MiB too: it bounds what a heap keeps unused at its top.
//! `MALLOC_ARENA_MAX`, `MALLOC_MMAP_THRESHOLD_` or `MALLOC_TRIM_THRESHOLD_` in the environment is
//! the operator's choice and is left alone.

/// Large blocks from this size up are mapped on their own and unmapped when freed, bytes.
pub const MMAP_THRESHOLD_BYTES: i32 = 4 * 1024 * 1024;

/// Most malloc heaps (arenas) the process keeps.
pub const ARENA_MAX: i32 = 2;

/// Free memory at the top of a heap beyond this is returned to the system, bytes.
pub const TRIM_THRESHOLD_BYTES: i32 = 4 * 1024 * 1024;

/// What [`tune_allocator`] set: each `None` was left to the environment or is not glibc.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AllocatorTuning {
    pub arena_max: Option<i32>,
    pub mmap_threshold_bytes: Option<i32>,
    pub trim_threshold_bytes: Option<i32>,
}

/// Apply [`ARENA_MAX`], [`MMAP_THRESHOLD_BYTES`] and [`TRIM_THRESHOLD_BYTES`] (glibc only;
/// process-wide, so the binary calls it once, before its runtime starts threads).
pub fn tune_allocator() -> AllocatorTuning {
    let mut tuning = AllocatorTuning::default();
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        let set = |env: &str, param: libc::c_int, value: i32| {
            // SAFETY: mallopt only records a tuning parameter; it is thread-safe and takes plain
            // integers. It returns 1 on success.
            (std::env::var_os(env).is_none() && unsafe { libc::mallopt(param, value) } == 1).then_some(value)
        };
        tuning.arena_max = set("MALLOC_ARENA_MAX", libc::M_ARENA_MAX, ARENA_MAX);
        tuning.mmap_threshold_bytes = set(
            "MALLOC_MMAP_THRESHOLD_",
            libc::M_MMAP_THRESHOLD,
            MMAP_THRESHOLD_BYTES,
        );
        tuning.trim_threshold_bytes = set(
            "MALLOC_TRIM_THRESHOLD_",
            libc::M_TRIM_THRESHOLD,
            TRIM_THRESHOLD_BYTES,
        );
    }
    tuning
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    #[test]
    fn glibc_takes_both_settings_unless_the_environment_sets_them() {
        let tuning = tune_allocator();
        let expect = |env: &str, value: i32| std::env::var_os(env).is_none().then_some(value);
        assert_eq!(tuning.arena_max, expect("MALLOC_ARENA_MAX", ARENA_MAX));
        assert_eq!(
            tuning.mmap_threshold_bytes,
            expect("MALLOC_MMAP_THRESHOLD_", MMAP_THRESHOLD_BYTES)
        );
        assert_eq!(
            tuning.trim_threshold_bytes,
            expect("MALLOC_TRIM_THRESHOLD_", TRIM_THRESHOLD_BYTES)
        );
    }
}
