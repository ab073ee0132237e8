//! `verify`: the proof obligations of DESIGN.md section 5 as a table of verdicts, for the
//! paper's design and the corrected one (see `docs/verify.md`).
//!
//! ```text
//! verify [MODEL.toml ...] [--threads N] [--max-states N] [--json] [--only NAME] [--write-proofs DIR]
//! ```
//! Without a file it verifies the built-in paper scenario (`models/paper.toml`). Exit codes: 0
//! every verdict matches the model's expectations, 1 one does not, 2 bad input.

#[path = "../verify/mod.rs"]
mod verify;

use std::process::ExitCode;

fn main() -> ExitCode {
    verify::main()
}
