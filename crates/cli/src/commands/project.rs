//! `des project A --events e1,e2,... [--quotient] -o OUT`: natural projection (DESIGN.md
//! section 3: the observer by default, the paper's epsilon-merge quotient with `--quotient`).

use std::path::PathBuf;

use serde_json::{Value, json};

use des::language::{Lang, WordWitness, language_equal_with};
use des::project::{project_observer_ids, project_quotient_ids};
use des::{Automaton, DesError, Verdict};

use super::Ctx;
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
}

/// Projects, writes the result, and reports whether the two forms of projection have the same
/// languages (and a shortest string where they differ; `forms_agree` is `null` when the
/// comparison would exceed its budget).
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_output(&args.output)?;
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
        match project_observer_ids(&a, &ids, Some(COMPARISON_BUDGET)) {
            Ok(o) => Some(o),
            Err(DesError::TooLarge { .. }) => None,
            Err(e) => return Err(fail(e).into()),
        }
    } else {
        Some(project_observer_ids(&a, &ids, None).map_err(fail)?)
    };
    let form = if args.quotient {
        "quotient"
    } else {
        "observer"
    };
    let mut extra = vec![("projection", Value::from(form))];
    let comparison = match &observer {
        None => Verdict::Unknown(format!(
            "the observer has more than {COMPARISON_BUDGET} states"
        )),
        Some(observer) => compare(&quotient, observer),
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
        observer.expect("the observer is computed without a budget when requested")
    };
    ctx.save_and_report(&result, &args.output, &extra)
}

/// Compares the generated, then the marked languages of the two forms.
fn compare(quotient: &Automaton, observer: &Automaton) -> Verdict<WordWitness> {
    for which in [Lang::Generated, Lang::Marked] {
        match language_equal_with(quotient, observer, which, Some(COMPARISON_BUDGET)) {
            Verdict::Holds => {}
            other => return other,
        }
    }
    Verdict::Holds
}
