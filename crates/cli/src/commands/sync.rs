//! `des sync A B [C...] -o OUT`: parallel composition (the paper's Definition 2).

use std::path::PathBuf;

use des::compose::{ComposeOptions, sync_with};

use super::Ctx;
use crate::files;

/// Arguments of `des sync`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Two or more automata.
    #[arg(required = true, num_args = 2..)]
    pub inputs: Vec<PathBuf>,
    /// The output file (.gen, .json or .dot).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Composes the inputs; product states are named `q1|q2|...` after their components (not
/// under `--anonymous`, which saves building the names).
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_output(&args.output)?;
    let operands = args
        .inputs
        .iter()
        .map(|p| files::load_operand(p))
        .collect::<Result<Vec<_>, _>>()?;
    let refs: Vec<_> = operands.iter().collect();
    let options = ComposeOptions {
        name_states: !ctx.anonymous,
        max_states: None,
    };
    let result = sync_with(&refs, &options)?;
    ctx.save_and_report(&result, &args.output, &[])
}
