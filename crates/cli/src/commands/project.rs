//! `des project A --events e1,e2,... [--quotient] -o OUT`: natural projection (DESIGN.md
//! section 3: the observer by default, the paper's epsilon-merge quotient with `--quotient`).

use std::path::PathBuf;

use serde_json::{Value, json};

use des::language::{Lang, WordWitness, language_equal_within};
use des::lockstep::Budget;
use des::project::{project_observer_within, project_quotient_ids};
use des::{Automaton, DesError, Verdict};

use super::Ctx;
use crate::budget::{BudgetArgs, Stopped};
use crate::files::{self, InputError};
use crate::report::word_text;

/// The most states the comparison of the two forms may build (the observer when only the
/// quotient was asked for, and each determinization inside the language comparison).
const COMPARISON_BUDGET: usize = 1_000_000;

/// Arguments of `des project`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The automaton.
    pub input: PathBuf,
    /// The events kept, separated by commas (every one must be in the automaton's alphabet).
    #[arg(long, value_delimiter = ',', required = true)]
    pub events: Vec<String>,
    /// The paper's quotient (merge states related by erased events) instead of the observer.
    #[arg(long)]
    pub quotient: bool,
    /// The output file (.gen, .json, .fsm, .wmod, .cif or .dot).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The bounds of the observer (the output, or with --quotient only the comparison) and of
    /// the comparison of the two forms.
    #[command(flatten)]
    pub budget: BudgetArgs,
}

/// Projects, writes the result, and reports whether the two forms of projection have the same
/// languages (and a shortest string where they differ; `forms_agree` is `null` when the
/// comparison would exceed its budget). A limit that stops the observer when it is the output
/// stops the command with [`Stopped`]; one that stops the comparison leaves it undecided.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_output(&args.output)?;
    let budget = args.budget.budget("observer states");
    // The comparison is a side report: never beyond its own bound, whatever --max-states says.
    let comparison_budget = Budget {
        max_states: Some(
            budget
                .max_states
                .map_or(COMPARISON_BUDGET, |m| m.min(COMPARISON_BUDGET)),
        ),
        limit: budget.limit.clone(),
    };
    let a = files::load_operand(&args.input)?;
    let keep: Vec<&str> = args
        .events
        .iter()
        .map(|e| e.trim())
        .filter(|e| !e.is_empty())
        .collect();
    if let Some(unknown) = keep.iter().find(|e| !a.alphabet().contains(e)) {
        let known: Vec<&str> = a.alphabet().names().collect();
        return Err(InputError::new(
            &args.input,
            format!(
                "--events names unknown event '{unknown}' (the alphabet is: {})",
                known.join(", ")
            ),
        )
        .into());
    }
    let fail = |e| InputError::from_des(&args.input, e);
    let ids = a.alphabet().ids_of(keep.iter().copied()).map_err(fail)?;
    let quotient = project_quotient_ids(&a, &ids).map_err(fail)?;
    let observer = if args.quotient {
        // Only needed for the comparison: bounded, since the subset construction can explode.
        match project_observer_within(&a, &ids, &comparison_budget) {
            Ok(o) => Ok(o),
            Err(e @ (DesError::TooLarge { .. } | DesError::Stopped(_))) => Err(e.to_string()),
            Err(e) => return Err(fail(e).into()),
        }
    } else {
        Ok(
            project_observer_within(&a, &ids, &budget).map_err(|e| match e {
                e @ (DesError::TooLarge { .. } | DesError::Stopped(_)) => Stopped::or_error(
                    format!("the observer projection of {}", args.input.display()),
                    e,
                ),
                other => fail(other).into(),
            })?,
        )
    };
    let form = if args.quotient {
        "quotient"
    } else {
        "observer"
    };
    let mut extra = vec![("projection", Value::from(form))];
    let comparison = match &observer {
        Err(reason) => Verdict::Unknown(format!("the observer was not built: {reason}")),
        Ok(observer) => compare(&quotient, observer, &comparison_budget),
    };
    match comparison {
        Verdict::Holds => extra.push(("forms_agree", Value::Bool(true))),
        Verdict::Unknown(reason) => {
            extra.push(("forms_agree", Value::Null));
            extra.push(("comparison", Value::from(format!("not decided: {reason}"))));
        }
        Verdict::Violated(w) => {
            let lang = match w.language {
                Lang::Generated => "generated",
                Lang::Marked => "marked",
            };
            let (has, lacks) = if w.in_left {
                ("quotient", "observer")
            } else {
                ("observer", "quotient")
            };
            extra.push(("forms_agree", Value::Bool(false)));
            extra.push((
                "difference",
                json!({"language": lang, "word": w.word, "text": format!(
                    "the {has}'s {lang} language has '{}', the {lacks}'s does not",
                    word_text(&w.word)
                )}),
            ));
        }
    }
    let result = if args.quotient {
        quotient
    } else {
        match observer {
            Ok(o) => o,
            // Not reached: without --quotient a stopped observer has returned above.
            Err(reason) => {
                return Err(Stopped {
                    what: format!("the observer projection of {}", args.input.display()),
                    reason,
                }
                .into());
            }
        }
    };
    ctx.save_and_report(&result, &args.output, &extra)
}

/// Compares the generated, then the marked languages of the two forms.
fn compare(quotient: &Automaton, observer: &Automaton, budget: &Budget) -> Verdict<WordWitness> {
    for which in [Lang::Generated, Lang::Marked] {
        match language_equal_within(quotient, observer, which, budget) {
            Verdict::Holds => {}
            other => return other,
        }
    }
    Verdict::Holds
}
