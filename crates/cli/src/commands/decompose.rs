//! `des decompose A --agent a,b --agent b,c [--agents FILE] [--quotient] [-o DIR]`: whether `A`
//! is decomposable into its agents' projections, `A ≅ P_1(A) || ... || P_n(A)` (the paper's
//! Lemma 5 and Theorem 1; DESIGN.md section 3, MATH.md section 2, `docs/decompose.md`).
//!
//! Prints every condition DC1-DC4 with its verdict and witness, the direct test in the chosen
//! projection form and in the other one, and where the two forms of projection differ; with
//! `-o DIR` writes the local automata `DIR/agent1.gen`, `DIR/agent2.gen`, ... (`--format` for
//! `.json` or `.dot`). `--json` prints one object with the verdict objects `dc1` ... `dc4` and
//! `direct`. Exit 0 whatever the verdicts; 2 on bad input, before any file is written.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::{Value, json};

use des::Verdict;
use des::decompose::{Agents, Options, Projection, Report, check};

use super::Ctx;
use crate::files::{self, InputError};
use crate::report::{counts_json, verdict_json};

/// Arguments of `des decompose`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The global automaton A (deterministic).
    pub input: PathBuf,
    /// One agent's event set, separated by commas; repeat for every agent.
    #[arg(long = "agent", value_name = "EVENTS")]
    pub agent: Vec<String>,
    /// A file with one agent's event set per line (events separated by commas or spaces; `#`
    /// starts a comment); read after the --agent sets.
    #[arg(long, value_name = "FILE")]
    pub agents: Option<PathBuf>,
    /// Use the paper's quotient projection (merge states related by erased events) instead of
    /// the observer for the local automata, DC3, DC4 and the direct verdict.
    #[arg(long)]
    pub quotient: bool,
    /// Write the local automata to this directory as agent1.gen, agent2.gen, ...
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// The format of the local automata written with -o: gen, json, fsm, wmod, cif or dot.
    #[arg(long, default_value = "gen", value_name = "EXT")]
    pub format: String,
    /// The largest observer projection or team composition built; beyond it the verdicts that
    /// need it are unknown.
    #[arg(long, default_value_t = 1 << 20, value_name = "N")]
    pub max_states: usize,
    /// The memory budget of the projections and team compositions (beyond it the verdicts that
    /// need them are unknown).
    #[command(flatten)]
    pub memory: crate::budget::MemoryArgs,
}

/// Splits one agent's event list: commas and whitespace separate, empty items are dropped.
fn split_events(list: &str) -> Vec<String> {
    list.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(str::to_string)
        .collect()
}

/// Reads an agents file: one event set per non-empty line, `#` comments.
fn read_agents(path: &Path) -> Result<Vec<(usize, Vec<String>)>, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(path, format!("cannot read: {e}")))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let content = line.split('#').next().unwrap_or("");
        let events = split_events(content);
        if !events.is_empty() {
            out.push((i + 1, events));
        }
    }
    if out.is_empty() {
        return Err(InputError::new(path, "no agent event set in the file"));
    }
    Ok(out)
}

/// Decides decomposability, writes the local automata if asked, and reports.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_format_name(&args.format)?;
    let ext = args.format.as_str();
    let a = files::load_deterministic(&args.input)?;
    // Every set with where it came from, so that an unknown event names its source.
    let mut sets: Vec<Vec<String>> = args.agent.iter().map(|s| split_events(s)).collect();
    let mut lines: Vec<Option<usize>> = vec![None; sets.len()];
    if let Some(path) = &args.agents {
        for (line, events) in read_agents(path)? {
            sets.push(events);
            lines.push(Some(line));
        }
    }
    if sets.is_empty() {
        anyhow::bail!("give the agents' event sets with --agent EVENTS (repeat) or --agents FILE");
    }
    for (i, set) in sets.iter().enumerate() {
        if let Some(unknown) = set.iter().find(|e| !a.alphabet().contains(e)) {
            let known: Vec<&str> = a.alphabet().names().collect();
            let message = format!(
                "agent {} names unknown event '{unknown}' (the alphabet of '{}' is: {})",
                i + 1,
                a.name(),
                known.join(", ")
            );
            return Err(match (&args.agents, lines[i]) {
                (Some(file), Some(line)) => InputError {
                    file: file.clone(),
                    line: Some(line),
                    message,
                },
                _ => InputError::new(&args.input, message),
            }
            .into());
        }
    }
    let agents = Agents::new(&a, &sets).map_err(|e| InputError::from_des(&args.input, e))?;
    args.memory.apply();
    let options = Options {
        max_states: Some(args.max_states),
        limit: checker::memory::des_limit(checker::memory::budget(), "states"),
    };
    let report = check(&a, &agents, &options).map_err(|e| InputError::from_des(&args.input, e))?;
    let form = if args.quotient {
        Projection::Quotient
    } else {
        Projection::Observer
    };

    // Render every output before writing any, so bad output leaves no partial set of files.
    let locals = &report.form(form).locals;
    let mut outputs: Vec<(PathBuf, String)> = Vec::new();
    if let Some(dir) = &args.output {
        if dir.exists() && !dir.is_dir() {
            return Err(InputError::new(dir, "-o must name a directory").into());
        }
        for (i, l) in locals.iter().enumerate() {
            let path = dir.join(format!("agent{}.{ext}", i + 1));
            outputs.push((path.clone(), files::render(&ctx.written(l), &path)?));
        }
        files::write_all_in(dir, &outputs)?;
    }

    let mut text = report.render(form);
    if args.output.is_some() {
        if outputs.is_empty() {
            text.push_str("no local automata written: they were not built within the budget\n");
        }
        for ((path, _), l) in outputs.iter().zip(locals) {
            text.push_str(&format!(
                "wrote {}: {} states, {} events, {} transitions\n",
                path.display(),
                l.num_states(),
                l.alphabet().len(),
                l.num_transitions()
            ));
        }
    }
    let written: Vec<String> = outputs
        .iter()
        .map(|(p, _)| p.display().to_string())
        .collect();
    ctx.emit(&text, &to_json(&report, form, &a, &written))
}

/// A verdict object in the project's convention, the witness serialized and explained.
fn verdict<W: Serialize + std::fmt::Display>(v: &Verdict<W>, holds_reason: Option<&str>) -> Value {
    let (as_value, reason) = match v {
        Verdict::Holds => (Verdict::Holds, holds_reason.map(str::to_string)),
        Verdict::Violated(w) => (
            Verdict::Violated(serde_json::to_value(w).expect("witnesses are plain data")),
            Some(w.to_string()),
        ),
        Verdict::Unknown(r) => (Verdict::Unknown(r.clone()), None),
    };
    verdict_json(&as_value, reason.as_deref())
}

fn to_json(report: &Report, form: Projection, a: &des::Automaton, written: &[String]) -> Value {
    let fr = report.form(form);
    let dc4_note = (form == Projection::Observer && fr.dc4.holds())
        .then_some("the observer projections are deterministic, so DC4 holds trivially");
    let all = report.conditions_hold(form);
    json!({
        "automaton": counts_json(a),
        "projection": form.word(),
        "agents": report.agents,
        "dc1": verdict(&report.dc1, None),
        "dc2": verdict(&report.dc2, None),
        "dc3": verdict(&fr.dc3, None),
        "dc4": verdict(&fr.dc4, dc4_note),
        "direct": verdict(&fr.direct, None),
        "direct_observer": verdict(&report.observer.direct, None),
        "direct_quotient": verdict(&report.quotient.direct, None),
        "conditions_hold": all,
        "decomposable": match fr.direct {
            Verdict::Holds => Value::Bool(true),
            Verdict::Violated(_) => Value::Bool(false),
            Verdict::Unknown(_) => Value::Null,
        },
        "locals": fr.locals.iter().map(counts_json).collect::<Vec<_>>(),
        "differences": report.differences,
        "outputs": written,
    })
}
