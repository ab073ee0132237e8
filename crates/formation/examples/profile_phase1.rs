//! Times the phases of obligation 6 on the paper scenario's phase 1 (510,592 states): the
//! build, the exploration and the properties after it, with the bytes per state; a profiling
//! aid beside the criterion bench `obligations/closed_loop_paper_phase1_*`, which times the
//! whole row.
//!
//! `cargo run --release -p formation --example profile_phase1 -- THREADS REPS [corrected]`.
//! With `REPS` = 1 it also times, per initial state, the successors (`SUCC_REPS` passes, 5 by
//! default), the collision and controllability invariants and the marking.
// The binaries' allocator (`cli`), so that this measures what they run.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use formation::closedloop::all_safe_tuples;
use formation::design::{Design, corrected::Corrected, paper::PAPER};
use formation::obligations::check_closed_loop;
use formation::scenario::Scenario;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let threads: usize = args
        .get(1)
        .map(|s| s.parse().expect("THREADS is a number"))
        .unwrap_or(2);
    let reps: usize = args
        .get(2)
        .map(|s| s.parse().expect("REPS is a number"))
        .unwrap_or(5);
    let corrected = args.get(3).is_some_and(|s| s == "corrected");
    let s = Scenario::paper();
    let f = s.formations.iter().find(|f| f.name == "phase1").unwrap();
    for _ in 0..reps {
        let t = Instant::now();
        let g = s.geometry(f).unwrap();
        let initial = all_safe_tuples(&g);
        let cl = if corrected {
            Corrected.narrow_closed_loop(g, &initial)
        } else {
            PAPER.narrow_closed_loop(g, &initial)
        }
        .unwrap();
        let build = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let r = check_closed_loop(&cl, threads, None, None).unwrap();
        let all = t.elapsed().as_secs_f64();
        let explore = r.stats.states as f64 / r.stats.states_per_second;
        if reps == 1 {
            println!(
                "events {} components {}",
                cl.alphabet().len(),
                cl.composition().len()
            );
            for n in cl.composition().component_names() {
                print!("{n} ");
            }
            println!();
            use checker::Model;
            let init = cl.initial_states().to_vec();
            let mut buf = Vec::new();
            let t = Instant::now();
            let mut n = 0usize;
            let k: usize = std::env::var("SUCC_REPS")
                .ok()
                .map(|s| s.parse().unwrap())
                .unwrap_or(5);
            for _ in 0..k {
                for &x in &init {
                    buf.clear();
                    cl.successors(x, &mut buf);
                    n += buf.len();
                }
            }
            let a = t.elapsed().as_secs_f64() / (k as f64 * init.len() as f64) * 1e9;
            let t = Instant::now();
            let mut m = 0usize;
            for _ in 0..5 {
                for &x in &init {
                    m += cl.collision(x).is_some() as usize;
                }
            }
            let b = t.elapsed().as_secs_f64() / (5.0 * init.len() as f64) * 1e9;
            let t = Instant::now();
            for _ in 0..5 {
                for &x in &init {
                    m += cl.disabled_uncontrollable(x).is_some() as usize;
                }
            }
            let c = t.elapsed().as_secs_f64() / (5.0 * init.len() as f64) * 1e9;
            let t = Instant::now();
            for _ in 0..5 {
                for &x in &init {
                    m += cl.is_marked(x) as usize;
                }
            }
            let d = t.elapsed().as_secs_f64() / (5.0 * init.len() as f64) * 1e9;
            println!(
                "init {} succ/state {:.2}: successors {a:.0} ns, collision {b:.0} ns, disabled_unc {c:.0} ns, marked {d:.0} ns ({m})",
                init.len(),
                n as f64 / (5.0 * init.len() as f64)
            );
        }
        println!(
            "build {build:.3} explore {explore:.3} props {:.3} total {:.3} states {} trans {} sps {:.0} bps {:.1} overall {:.0}/s",
            all - explore,
            build + all,
            r.stats.states,
            r.stats.transitions,
            r.stats.states_per_second,
            r.stats.bytes_per_state,
            r.stats.states as f64 / (build + all)
        );
    }
}
