//! `des product A B -o OUT`: the product (meet) of two automata.

use std::path::PathBuf;

use des::compose::{ComposeOptions, product_with};

use super::Ctx;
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
}

/// Builds the reachable product over the common events; states are named `qa|qb`.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_output(&args.output)?;
    let a = files::load_operand(&args.a)?;
    let b = files::load_operand(&args.b)?;
    let options = ComposeOptions {
        name_states: true,
        max_states: None,
        limit: None,
    };
    let result = product_with(&a, &b, &options)?;
    ctx.save_and_report(&result, &args.output, &[])
}
