//! `des minimize A -o OUT`: state minimization of a deterministic automaton.

use std::path::PathBuf;

use super::Ctx;
use crate::files::{self, InputError};

/// Arguments of `des minimize`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The automaton (must be deterministic: determinize it first otherwise).
    pub input: PathBuf,
    /// The output file (.gen, .json, .fsm, .wmod, .cif or .dot).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Writes the minimal deterministic automaton with the same generated and marked languages.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_output(&args.output)?;
    let a = files::load_deterministic(&args.input)?;
    let result = des::minimize::minimize(&a).map_err(|e| InputError::from_des(&args.input, e))?;
    ctx.save_and_report(&result, &args.output, &[])
}
