//! `des determinize A -o OUT`: the subset construction.

use std::path::PathBuf;

use super::Ctx;
use crate::files;

/// Arguments of `des determinize`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The automaton (may be nondeterministic).
    pub input: PathBuf,
    /// The output file (.gen, .json, .fsm, .wmod, .cif or .dot).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Writes a deterministic automaton with the same generated and marked languages.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_output(&args.output)?;
    let a = files::load_operand(&args.input)?;
    let result = des::determinize::determinize(&a);
    ctx.save_and_report(&result, &args.output, &[])
}
