//! `des bisim A B`: strong bisimulation (the paper's Definition 4), with a distinguishing play.

use std::path::PathBuf;

use des::Verdict;
use des::bisim::{BisimEnding, BisimOptions, Side, bisimilar_within};

use super::Ctx;
use crate::budget::BudgetArgs;
use crate::files;
use crate::report::{BooleanReport, word_text};

/// Arguments of `des bisim`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The first automaton (may be nondeterministic).
    pub a: PathBuf,
    /// The second automaton (may be nondeterministic).
    pub b: PathBuf,
    /// Also require related states to agree on marking (the paper ignores marking).
    #[arg(long)]
    pub marking: bool,
    /// The bounds of the search over pairs of states of two deterministic automata (beyond them
    /// the answer is unknown; the partition refinement for nondeterministic ones is no larger
    /// than the inputs).
    #[command(flatten)]
    pub budget: BudgetArgs,
}

/// Prints `true`, or `false` with a play of the bisimulation game the defender loses: each step
/// is a move on one side answered on the other, and the last position cannot be defended.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    let a = files::load_operand(&args.a)?;
    let b = files::load_operand(&args.b)?;
    let options = BisimOptions {
        respect_marking: args.marking,
    };
    let name = |side: Side| match side {
        Side::Left => args.a.display().to_string(),
        Side::Right => args.b.display().to_string(),
    };
    let budget = args.budget.budget("compared pairs of states");
    let report = match bisimilar_within(&a, &b, &options, &budget) {
        Verdict::Holds => BooleanReport::holds(),
        Verdict::Unknown(r) => BooleanReport::unknown(r),
        Verdict::Violated(w) => {
            let trace = w.trace();
            let mut lines = vec![format!("trace: {}", word_text(&trace))];
            if let Some((l, r)) = &w.start {
                lines.push(format!("start: {l} / {r}"));
            }
            for step in &w.steps {
                lines.push(format!(
                    "{} moves '{}', the other answers: {} / {}",
                    name(step.side),
                    step.event,
                    step.left,
                    step.right
                ));
            }
            let reason = match &w.ending {
                BisimEnding::Event { side, event } => format!(
                    "then {} can do '{event}' and {} cannot",
                    name(*side),
                    name(side.other())
                ),
                BisimEnding::Marking { side } => format!(
                    "then the state of {} is marked and that of {} is not",
                    name(*side),
                    name(side.other())
                ),
                BisimEnding::Initial { side } => format!(
                    "{} has an initial state and {} has none",
                    name(*side),
                    name(side.other())
                ),
            };
            let mut witness = serde_json::to_value(&w)?;
            witness["trace"] = serde_json::to_value(&trace)?;
            BooleanReport::violated(witness, lines, format!("not bisimilar: {reason}"))
        }
    };
    ctx.boolean(&report)
}
