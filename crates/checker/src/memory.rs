//! The memory budget of a run, held against the process's resident memory (DESIGN.md section 6:
//! a limit ends a run cleanly with the verdict unknown).
//!
//! A budget on the engine's own estimates alone let a run under a 4 GiB budget reach 11 GB
//! resident: the estimates missed the models' own tables, vectors grown by doubling, a level's
//! buffers and the allocator's slack. So the engine measures instead: [`resident`] is the
//! process's resident set as the kernel counts it (Linux: `VmRSS` of `/proc/self/status`, the
//! one thing this crate reads from the system), and a search stops with unknown as soon as the
//! resident set plus what it is about to allocate would exceed the budget
//! (`Meter::exceeds`). Where the resident set cannot be read, the estimates are all there is,
//! and the budget bounds the engine's own structures only.
//!
//! The budget is a property of the process, so its default is process-wide: [`set_budget`]
//! (the binaries' `--memory` flag) sets what [`crate::Config::default`] starts from.

use std::sync::atomic::{AtomicU64, Ordering};

/// The budget [`crate::Config::default`] starts from, when [`set_budget`] was not called: 4 GiB.
pub const DEFAULT_BUDGET: u64 = 4 << 30;

static BUDGET: AtomicU64 = AtomicU64::new(DEFAULT_BUDGET);

/// Sets the memory budget of every run configured from now on by [`crate::Config::default`].
pub fn set_budget(bytes: u64) {
    BUDGET.store(bytes, Ordering::Relaxed);
}

/// The process-wide default memory budget, in bytes.
pub fn budget() -> u64 {
    BUDGET.load(Ordering::Relaxed)
}

/// The process's resident memory in bytes, or `None` where it cannot be read (not Linux).
pub fn resident() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib << 10)
}

/// The memory budget `budget` (bytes) as a [`des::lockstep::Limit`]: the resident set read
/// every 65,536 nodes (or product states), the search stopped once it exceeds the budget. For
/// the work on crate `des` rather than on the engine, which keeps no estimate of its own: the
/// searches over products of `des::lockstep` (crate `formation`'s direct tests and
/// decentralization) and explicit products (`des::compose::ComposeOptions::limit`, the paper
/// design's abstract closed loops of obligations 4 and 5). `None` where the resident set cannot
/// be read. The reason counts what was met in `unit` ("nodes", "product states").
pub fn des_limit(budget: u64, unit: &'static str) -> Option<des::lockstep::Limit> {
    resident()?;
    Some(des::lockstep::Limit::new(Meter::EVERY, move |met| {
        let now = resident().unwrap_or(0);
        (now > budget).then(|| {
            format!(
                "memory budget of {budget} bytes exceeded after {met} {unit} ({} MiB resident)",
                now >> 20
            )
        })
    }))
}

/// `n` zeros of `T` (atomic integers: bitmaps, tables, counters), allocated zeroed: the
/// allocator takes fresh pages from the kernel, already zero, and a page is first touched by
/// whoever writes it (the workers' probes, spread over threads), not by a fill beforehand. An
/// allocation failure aborts, as `Vec`'s own do.
pub(crate) fn zeroed<T: zerocopy::FromZeros>(n: usize) -> Vec<T> {
    T::new_vec_zeroed(n).unwrap_or_else(|_| {
        std::alloc::handle_alloc_error(
            std::alloc::Layout::array::<T>(n).unwrap_or(std::alloc::Layout::new::<T>()),
        )
    })
}

/// States (or nodes) between two readings of the resident set, in the engine's searches and in
/// [`des_limit`]'s: a reading costs some microseconds.
pub const READ_EVERY: u64 = 1 << 16;

/// Holds a budget against the resident memory during one search: the workers ask it, every
/// [`Meter::EVERY`] states, whether the memory still allows the bytes they are about to add.
pub(crate) struct Meter {
    budget: u64,
    /// Whether the resident set can be read here.
    measured: bool,
    /// States counted since the last reading.
    since: AtomicU64,
    /// The resident set at the last reading (0 when it cannot be read).
    last: AtomicU64,
}

impl Meter {
    /// States between two readings of the resident set.
    pub(crate) const EVERY: u64 = READ_EVERY;

    /// A meter of `budget` bytes, with a first reading.
    pub(crate) fn new(budget: u64) -> Self {
        let now = resident();
        Self {
            budget,
            measured: now.is_some(),
            since: AtomicU64::new(0),
            last: AtomicU64::new(now.unwrap_or(0)),
        }
    }

    /// Reads the resident set again now.
    pub(crate) fn read(&self) {
        if self.measured {
            self.last.store(resident().unwrap_or(0), Ordering::Relaxed);
            self.since.store(0, Ordering::Relaxed);
        }
    }

    /// The resident set at the last reading (0 where it cannot be read).
    pub(crate) fn last(&self) -> u64 {
        self.last.load(Ordering::Relaxed)
    }

    /// Counts `states` more states and reads the resident set again when [`Meter::EVERY`] have
    /// been counted since the last reading.
    pub(crate) fn count(&self, states: u64) {
        if self.measured && self.since.fetch_add(states, Ordering::Relaxed) + states >= Self::EVERY
        {
            self.read();
        }
    }

    /// Whether the budget is exceeded: by the resident set at the last reading plus the
    /// `more` bytes about to be allocated, where the resident set is measured; else by
    /// `estimate`, the engine's own account of everything it will then hold.
    pub(crate) fn exceeds(&self, estimate: u64, more: u64) -> bool {
        if self.measured {
            self.last().saturating_add(more) > self.budget
        } else {
            estimate > self.budget
        }
    }
}

// The tests that measure the process's resident set are `tests/resident.rs` and
// `tests/memory_budget.rs`, each a test binary of its own: here other tests allocate and free
// meanwhile.
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_meter_counts_the_pending_bytes() {
        let m = Meter::new(1 << 30);
        let base = m.last();
        // Measured here: the estimate does not count, what is to come does.
        assert!(base > 0);
        assert!(!m.exceeds(u64::MAX, 0));
        assert!(m.exceeds(0, (1 << 30) - base + 1));
        assert!(!m.exceeds(0, (1 << 30) - base));
    }
}
