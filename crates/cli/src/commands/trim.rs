//! `des trim A -o OUT`: the accessible and coaccessible part.

use std::path::PathBuf;

use super::Ctx;
use crate::files;

/// Arguments of `des trim`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The automaton.
    pub input: PathBuf,
    /// The output file (.gen, .json, .fsm, .wmod, .cif or .dot).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Removes the states that are not reachable from an initial state or cannot reach a marked one.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_output(&args.output)?;
    let a = files::load_operand(&args.input)?;
    let result = des::reach::trim(&a);
    ctx.save_and_report(&result, &args.output, &[])
}
