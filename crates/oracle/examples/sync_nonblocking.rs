//! Times `sync` of `.gen` files plus `is_nonblocking` of the result: our side of
//! `benches/compare_faudes.py`, which runs libFAUDES on the same files in the same run.
//!
//! Usage: `sync_nonblocking [--repeat N] FILE.gen...`
//! Prints one JSON object: `states`, `transitions`, `nonblocking`, and per repetition `seconds`
//! (composition and verdict together), `sync_seconds` and `nonblocking_seconds`; reading the
//! files is not timed.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use des::Automaton;

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let mut repeat = 5usize;
    let mut files: Vec<PathBuf> = Vec::new();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--repeat" => {
                let n = args.next().context("--repeat needs a number")?;
                repeat = n.parse().with_context(|| format!("bad --repeat '{n}'"))?;
            }
            _ => files.push(PathBuf::from(a)),
        }
    }
    if files.is_empty() {
        bail!("usage: sync_nonblocking [--repeat N] FILE.gen...");
    }
    let operands = files
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read {}", p.display()))?;
            des::format::faudes::parse(&text).with_context(|| format!("{}", p.display()))
        })
        .collect::<Result<Vec<Automaton>>>()?;
    let refs: Vec<&Automaton> = operands.iter().collect();
    let (mut sync_s, mut nonblocking_s, mut total_s) = (Vec::new(), Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        let product = des::compose::sync(&refs);
        let t1 = Instant::now();
        let nonblocking = des::nonblocking::is_nonblocking(&product).holds();
        let t2 = Instant::now();
        sync_s.push((t1 - t0).as_secs_f64());
        nonblocking_s.push((t2 - t1).as_secs_f64());
        total_s.push((t2 - t0).as_secs_f64());
        last = Some((product.num_states(), product.num_transitions(), nonblocking));
    }
    let (states, transitions, nonblocking) = last.expect("at least one repetition");
    println!(
        "{}",
        serde_json::json!({
            "states": states,
            "transitions": transitions,
            "nonblocking": nonblocking,
            "seconds": total_s,
            "sync_seconds": sync_s,
            "nonblocking_seconds": nonblocking_s,
        })
    );
    Ok(())
}
