//! `des controllable PLANT SPEC`: whether `L(SPEC)` is controllable with respect to `L(PLANT)`
//! and the plant's uncontrollable events, with a shortest witness.

use std::path::PathBuf;

use des::Verdict;
use des::control::is_controllable_within;

use super::Ctx;
use crate::budget::BudgetArgs;
use crate::files::{self, InputError};
use crate::report::{BooleanReport, word_text};

/// Arguments of `des controllable`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The plant (deterministic); its flags decide which events are controllable.
    pub plant: PathBuf,
    /// The specification (deterministic); plant events it lacks are unconstrained.
    pub spec: PathBuf,
    /// The bounds of the search (beyond them the answer is unknown).
    #[command(flatten)]
    pub budget: BudgetArgs,
}

/// Prints `true`, or `false` with the string after which the plant can do an uncontrollable
/// event the specification disables; `unknown` with the reason when a limit stops the search.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    let plant = files::load_deterministic(&args.plant)?;
    let spec = files::load_deterministic(&args.spec)?;
    let budget = args.budget.budget("closed-loop states");
    let verdict = is_controllable_within(&plant, &spec, &budget)
        .map_err(|e| InputError::from_des(&args.spec, e))?;
    let report = match verdict {
        Verdict::Holds => BooleanReport::holds(),
        Verdict::Unknown(r) => BooleanReport::unknown(r),
        Verdict::Violated(w) => BooleanReport::violated(
            serde_json::to_value(&w)?,
            vec![
                format!("string: {}", word_text(&w.string)),
                format!("event: {}", w.event),
            ],
            w.to_string(),
        ),
    };
    ctx.boolean(&report)
}
