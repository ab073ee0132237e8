//! `des check A [B...]`: explores the parallel composition of the files (a module file gives all
//! its components) on the fly with the parallel checker (`checker` crate, DESIGN.md section 6)
//! and prints the reachable states and transitions, and the deadlock and nonblocking verdicts
//! with shortest witnesses.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context as _;
use serde_json::{Value, json};

use checker::{Composition, Counterexample, Progress, PropertyVerdict};
use des::Verdict;

use super::Ctx;
use crate::files;
use crate::report::verdict_json;

/// Arguments of `des check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The component automata (shared events synchronize by name); a module file (.wmod,
    /// .cif) gives all its components.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Stop with verdict unknown beyond this many reachable states.
    #[arg(long)]
    pub max_states: Option<u64>,
    /// The memory budget.
    #[command(flatten)]
    pub memory: crate::budget::MemoryArgs,
    /// A distributed run (`docs/distributed.md`).
    #[command(flatten)]
    pub cluster: crate::cluster::ClusterArgs,
}

fn witness_json(c: &Counterexample) -> Value {
    json!({"events": c.events, "states": c.states})
}

fn verdict_value(v: &PropertyVerdict) -> Value {
    let reason = v.witness().and_then(|c| c.detail.clone());
    verdict_json(&v.clone().map(|c| witness_json(&c)), reason.as_deref())
}

fn verdict_text(name: &str, v: &PropertyVerdict) -> String {
    match v {
        Verdict::Holds => format!("{name}: holds\n"),
        Verdict::Unknown(r) => format!("{name}: unknown ({r})\n"),
        Verdict::Violated(c) => format!("{name}: violated after {} events\n  path: {c}\n", c.len()),
    }
}

/// Loads the files, explores, prints.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    args.memory.apply();
    let automata = files::load_operands(&args.inputs)?;
    let model = Composition::of(&automata.iter().collect::<Vec<_>>())
        .context("cannot compose the inputs")?;
    let session = args
        .cluster
        .start(args.threads)
        .map_err(anyhow::Error::msg)?;
    let bar = if ctx.json || !session.primary {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new_spinner();
        b.enable_steady_tick(Duration::from_millis(200));
        b
    };
    let show = |p: &Progress| {
        bar.set_message(format!(
            "depth {}: {} states, {} transitions, frontier {}",
            p.depth, p.states, p.transitions, p.frontier
        ));
    };
    let report = model
        .checker()
        .threads(args.threads)
        .max_states(args.max_states)
        .nonblocking()
        .progress(&show)
        .run()
        .context("cannot run the checker")?;
    bar.finish_and_clear();
    let session_primary = session.primary;
    let s = &report.stats;
    let value = json!({
        "components": automata.len(),
        "events": model.alphabet().len(),
        "states": s.states,
        "transitions": s.transitions,
        "depth": s.depth,
        "complete": s.complete,
        "deadlock": verdict_value(&report.deadlock),
        "nonblocking": report.nonblocking.as_ref().map(verdict_value),
        "stats": {
            "seconds": s.seconds,
            "states_per_second": s.states_per_second,
            "bytes_per_state": s.bytes_per_state,
            "peak_bytes": s.peak_bytes,
            "dense": s.dense,
            "threads": s.threads,
        },
    });
    let mut text = format!(
        "composition of {} automata, {} events\nstates: {}{}\ntransitions: {}\ndepth: {}\n",
        automata.len(),
        model.alphabet().len(),
        s.states,
        if s.complete { "" } else { " (partial)" },
        s.transitions,
        s.depth
    );
    text.push_str(&verdict_text("deadlock", &report.deadlock));
    if let Some(nb) = &report.nonblocking {
        text.push_str(&verdict_text("nonblocking", nb));
    }
    text.push_str(&format!(
        "explored in {:.3} s ({:.0} states/s, {:.1} bytes/state, {} threads, {} visited set)\n",
        s.seconds,
        s.states_per_second,
        s.bytes_per_state,
        s.threads,
        if s.dense { "bitmap" } else { "hash" }
    ));
    session.finish().map_err(anyhow::Error::msg)?;
    if session_primary {
        ctx.emit(&text, &value)?;
    }
    Ok(())
}
