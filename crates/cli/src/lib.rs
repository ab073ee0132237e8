//! Shared code of the binaries: file loading and saving by extension ([`files`]), one-line input
//! errors with file and line ([`files::InputError`]), JSON verdict reports ([`report`]), and the
//! subcommands of `des` ([`commands`], one module per subcommand), and the designs from
//! automaton files of `verify` and `simulate` ([`designs`]).
//!
//! Exit codes (DESIGN.md section 8): 0 the command ran, 1 an expectation was not met (`verify`,
//! `simulate`), 2 bad input or a usage error.

/// The allocator of every binary: mimalloc, which keeps the pages a run frees for what it
/// allocates next (glibc's malloc hands large blocks back to the kernel, and the next one
/// is faulted in anew; docs/checker.md, "The allocator").
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

pub mod budget;
pub mod cluster;
pub mod commands;
pub mod designs;
pub mod files;
pub mod report;
