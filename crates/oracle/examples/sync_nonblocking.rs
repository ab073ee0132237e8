//! Times `sync` of `.gen` files plus `is_nonblocking` of the result: our side of
//! `benches/compare_faudes.py`, which runs libFAUDES on the same files in the same run.
//!
//! Usage: `sync_nonblocking [--repeat N] [--write-transfer-line DIR] FILE.gen...`
//! Prints one JSON object: `states`, `transitions`, `nonblocking`, and `seconds` (one entry per
//! repetition, the composition and the verdict together; reading the files is not timed).
//! `--write-transfer-line DIR` writes the ten-machine transfer line's 19 `.gen` files to `DIR`
//! first and adds them to the inputs.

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
            "--write-transfer-line" => {
                let dir = PathBuf::from(args.next().context("--write-transfer-line needs DIR")?);
                std::fs::create_dir_all(&dir)
                    .with_context(|| format!("cannot create {}", dir.display()))?;
                for a in oracle::models::transfer_line(10) {
                    let path = dir.join(format!("{}.gen", a.name()));
                    let text = des::format::faudes::write(&a)?;
                    std::fs::write(&path, text)
                        .with_context(|| format!("cannot write {}", path.display()))?;
                    files.push(path);
                }
            }
            _ => files.push(PathBuf::from(a)),
        }
    }
    if files.is_empty() {
        bail!("usage: sync_nonblocking [--repeat N] [--write-transfer-line DIR] FILE.gen...");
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
    let mut seconds = Vec::with_capacity(repeat);
    let mut last = None;
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        let product = des::compose::sync(&refs);
        let nonblocking = des::nonblocking::is_nonblocking(&product).holds();
        seconds.push(t.elapsed().as_secs_f64());
        last = Some((product.num_states(), product.num_transitions(), nonblocking));
    }
    let (states, transitions, nonblocking) = last.expect("at least one repetition");
    let files: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
    println!(
        "{}",
        serde_json::json!({
            "states": states,
            "transitions": transitions,
            "nonblocking": nonblocking,
            "seconds": seconds,
            "files": files,
        })
    );
    Ok(())
}
