//! `des sync A [B...] -o OUT`: parallel composition (the paper's Definition 2); a module file
//! contributes all its components.

use std::path::PathBuf;

use des::compose::{ComposeOptions, sync_with};

use super::Ctx;
use crate::budget::{BudgetArgs, Stopped, file_list};
use crate::files;

/// Arguments of `des sync`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The automata; a module file (.wmod, .cif) gives all its components.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The output file (.gen, .json, .fsm, .wmod, .cif or .dot).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The bounds of the construction.
    #[command(flatten)]
    pub budget: BudgetArgs,
}

/// Composes the inputs; product states are named `q1|q2|...` after their components (not
/// under `--anonymous`, which saves building the names); a limit stops it with [`Stopped`].
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_output(&args.output)?;
    let operands = files::load_operands(&args.inputs)?;
    let refs: Vec<_> = operands.iter().collect();
    let budget = args.budget.budget("product states");
    let options = ComposeOptions {
        name_states: !ctx.anonymous,
        max_states: budget.max_states,
        limit: budget.limit,
    };
    let result = sync_with(&refs, &options).map_err(|e| {
        let files: Vec<_> = args.inputs.iter().map(PathBuf::as_path).collect();
        Stopped::or_error(format!("the composition of {}", file_list(&files)), e)
    })?;
    ctx.save_and_report(&result, &args.output, &[])
}
