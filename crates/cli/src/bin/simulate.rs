//! `simulate`: flies the paper's scenario (or a scenario file) and checks the trace against the
//! verified model (see `docs/simulate.md`).
//!
//! ```text
//! simulate [SCENARIO.toml] [--out DIR] [--design paper|corrected] [--json] [--no-files] [--plots-only]
//! ```
//! Exit codes: 0 the trace is consistent, every follower reached its formation and the minimum
//! separation stayed above `d_safe`; 1 otherwise; 2 bad input.

#[path = "../simulate/mod.rs"]
mod simulate;

use std::process::ExitCode;

fn main() -> ExitCode {
    simulate::main()
}
