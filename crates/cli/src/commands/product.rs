//! `des product A B -o OUT`: the product (meet) of two automata.

use std::path::PathBuf;

use des::compose::{ComposeOptions, product_with};

use super::Ctx;
use crate::budget::{BudgetArgs, Stopped};
use crate::files;

/// Arguments of `des product`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The first automaton.
    pub a: PathBuf,
    /// The second automaton.
    pub b: PathBuf,
    /// The output file (.gen, .json, .fsm, .wmod, .cif or .dot).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The bounds of the construction.
    #[command(flatten)]
    pub budget: BudgetArgs,
}

/// Builds the reachable product over the common events; states are named `qa|qb`. A limit
/// stops it with [`Stopped`].
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_output(&args.output)?;
    let a = files::load_operand(&args.a)?;
    let b = files::load_operand(&args.b)?;
    let budget = args.budget.budget("product states");
    let options = ComposeOptions {
        name_states: true,
        max_states: budget.max_states,
        limit: budget.limit,
    };
    let result = product_with(&a, &b, &options).map_err(|e| {
        let what = format!(
            "the product of {} and {}",
            args.a.display(),
            args.b.display()
        );
        Stopped::or_error(what, e)
    })?;
    ctx.save_and_report(&result, &args.output, &[])
}
