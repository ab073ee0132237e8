//! `des determinize A -o OUT`: the subset construction.

use std::path::PathBuf;

use super::Ctx;
use crate::budget::{BudgetArgs, Stopped};
use crate::files;

/// Arguments of `des determinize`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The automaton (may be nondeterministic).
    pub input: PathBuf,
    /// The output file (.gen, .json, .fsm, .wmod, .cif or .dot).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The bounds of the construction.
    #[command(flatten)]
    pub budget: BudgetArgs,
}

/// Writes a deterministic automaton with the same generated and marked languages; a limit stops
/// the subset construction with [`Stopped`].
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_output(&args.output)?;
    let a = files::load_operand(&args.input)?;
    let budget = args.budget.budget("determinized states");
    let result = des::determinize::determinize_within(&a, &budget).map_err(|e| {
        Stopped::or_error(
            format!("the determinization of {}", args.input.display()),
            e,
        )
    })?;
    ctx.save_and_report(&result, &args.output, &[])
}
