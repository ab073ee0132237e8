//! The resident set as `checker::memory::resident` reads it, in a test binary of its own with
//! no other test. Beside other tests it is not a measurement: the library's tests allocate and
//! free hundreds of megabytes side by side (410 MB resident before a 64 MiB vector was touched,
//! 221 MB after it, in CI), and even one test that ran before it on another thread left freed
//! memory the allocator handed back meanwhile (276 MB before, 71 MB after).

#![cfg(target_os = "linux")]

use checker::memory::resident;

#[test]
fn the_resident_set_grows_with_what_is_touched() {
    let before = resident().expect("Linux has /proc/self/status");
    let big: Vec<u8> = std::hint::black_box(vec![1; 64 << 20]);
    let after = resident().expect("readable");
    // The allocator may reuse pages it already holds: half of it is enough.
    assert!(after >= before + (32 << 20), "{before} -> {after}");
    drop(std::hint::black_box(big));
}
