//! `des convert IN -o OUT`: the same automaton in another format.

use std::path::PathBuf;

use super::Ctx;
use crate::files;

/// Arguments of `des convert`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The automaton (.gen or .json).
    pub input: PathBuf,
    /// The output file (.gen, .json or .dot).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Reads IN and writes it in the format of OUT's extension; an automaton without an initial
/// state is converted as it is.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_output(&args.output)?;
    let a = files::load(&args.input)?;
    ctx.save_and_report(&a, &args.output, &[])
}
