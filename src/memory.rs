//! The process's use of the C allocator.
//!
//! glibc's malloc serves a block above its mmap threshold (128 KiB at start) by a mapping of
//! its own, returned to the system when freed; but each time such a block is freed it raises
//! the threshold to that block's size (up to 32 MiB: "dynamic mmap threshold", mallopt(3)).
//! Building a scene frees large blocks (the lattice's claimed set as it grows, the solid
//! state of a liquid-only scene), so that the buffers of up to 32 MiB made after it (at a
//! million particles, every per-particle f64 array) come from the heap, where the blocks
//! freed between them stay resident. Measured on the million-particle dam-break bench: 10
//! bytes per particle of resident memory that no buffer holds (peak RSS 288.6 against 278.0
//! bytes per particle with the threshold held at 128 KiB).

/// Holds glibc's mmap threshold at its initial 128 KiB (which also turns off its dynamic
/// raising), so that every large block goes back to the system when freed. Call it once,
/// before any large allocation. A no-op on other C libraries.
pub fn return_large_blocks() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets an allocator parameter; it is called before any thread
    // starts (glibc's malloc locks its own state in any case).
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 128 * 1024);
    }
}
