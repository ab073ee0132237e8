//! `des equal A B`: equality of the marked and generated languages, with a shortest
//! distinguishing string.

use std::path::PathBuf;

use serde_json::json;

use des::Verdict;
use des::language::{Lang, languages_equal_within};

use super::Ctx;
use crate::budget::BudgetArgs;
use crate::files;
use crate::report::{BooleanReport, word_text};

/// Arguments of `des equal`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The first automaton.
    pub a: PathBuf,
    /// The second automaton.
    pub b: PathBuf,
    /// The bounds of the search (beyond them the answer is unknown).
    #[command(flatten)]
    pub budget: BudgetArgs,
}

/// Prints `true` when `L(A) = L(B)` and `Lm(A) = Lm(B)`, else `false` and a shortest string in
/// one language and not the other (generated languages are compared first); `unknown` with the
/// reason when a limit stops a determinization or the search.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    let a = files::load_operand(&args.a)?;
    let b = files::load_operand(&args.b)?;
    let budget = args.budget.budget("compared states");
    let report = match languages_equal_within(&a, &b, &budget) {
        Verdict::Holds => BooleanReport::holds(),
        Verdict::Unknown(r) => BooleanReport::unknown(r),
        Verdict::Violated(w) => {
            let lang = match w.language {
                Lang::Generated => "generated",
                Lang::Marked => "marked",
            };
            let (yes, no) = if w.in_left {
                (&args.a, &args.b)
            } else {
                (&args.b, &args.a)
            };
            let (yes, no) = (yes.display().to_string(), no.display().to_string());
            BooleanReport::violated(
                json!({"language": lang, "word": w.word, "in": yes, "not_in": no}),
                vec![format!("witness: {}", word_text(&w.word))],
                format!("the {lang} language of {yes} has this string, that of {no} does not"),
            )
        }
    };
    ctx.boolean(&report)
}
