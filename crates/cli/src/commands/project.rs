//! `des project A --events e1,e2,... [--quotient] -o OUT`: natural projection (DESIGN.md
//! section 3: the observer by default, the paper's epsilon-merge quotient with `--quotient`).

use std::path::PathBuf;

use serde_json::{Value, json};

use des::language::Lang;
use des::project::{project_observer, project_quotient, projections_differ};

use super::Ctx;
use crate::files::{self, InputError};
use crate::report::word_text;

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
    /// The output file (.gen, .json or .dot).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Projects, writes the result, and reports whether the two forms of projection agree (and a
/// shortest string where they differ).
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
    let result = if args.quotient {
        project_quotient(&a, &keep)
    } else {
        project_observer(&a, &keep)
    }
    .map_err(fail)?;
    let form = if args.quotient {
        "quotient"
    } else {
        "observer"
    };
    let mut extra = vec![("projection", Value::from(form))];
    match projections_differ(&a, &keep).map_err(fail)? {
        None => extra.push(("forms_agree", Value::Bool(true))),
        Some(w) => {
            let lang = match w.language {
                Lang::Generated => "generated",
                Lang::Marked => "marked",
            };
            extra.push(("forms_agree", Value::Bool(false)));
            extra.push((
                "difference",
                json!({"language": lang, "word": w.word, "text": format!(
                    "the quotient's {lang} language has '{}', the observer's does not",
                    word_text(&w.word)
                )}),
            ));
        }
    }
    ctx.save_and_report(&result, &args.output, &extra)
}
