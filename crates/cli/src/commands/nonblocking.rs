//! `des nonblocking A`: whether every reachable state can reach a marked state, with a
//! shortest path to a blocking state.

use std::path::PathBuf;

use serde_json::json;

use des::Verdict;
use des::nonblocking::is_nonblocking;

use super::Ctx;
use crate::files;
use crate::report::BooleanReport;

/// Arguments of `des nonblocking`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The automaton.
    pub input: PathBuf,
}

/// Prints `true`, or `false` with the path from the initial state to a reachable state from
/// which no marked state is reachable.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    let a = files::load_operand(&args.input)?;
    let report = match is_nonblocking(&a) {
        Verdict::Holds => BooleanReport::holds(),
        Verdict::Unknown(r) => BooleanReport::unknown(r),
        Verdict::Violated(w) => {
            let mut path = w.states.first().cloned().unwrap_or_default();
            for (e, q) in w.events.iter().zip(w.states.iter().skip(1)) {
                path.push_str(&format!(" -{e}-> {q}"));
            }
            BooleanReport::violated(
                json!({"events": w.events, "states": w.states}),
                vec![format!("path: {path}")],
                format!(
                    "state '{}' is reachable and no marked state is reachable from it",
                    w.blocking_state()
                ),
            )
        }
    };
    ctx.boolean(&report)
}
