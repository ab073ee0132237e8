//! A search of `des::lockstep` under `checker::memory::des_limit` stops at the memory budget, in
//! a test binary of its own: it measures the process's resident set, which other tests'
//! allocations and frees would move (see `tests/resident.rs`).

#![cfg(target_os = "linux")]

use checker::memory::{READ_EVERY as EVERY, des_limit, resident};
use des::lockstep::{End, Search, Step, from_fn};

#[test]
fn a_lockstep_search_stops_at_the_memory_budget() {
    // A chain of nodes, each holding a kibibyte: it never ends by itself.
    let mut chain = from_fn(|n: &Vec<u8>, push: &mut dyn FnMut((), Vec<u8>)| {
        let mut next = vec![0u8; 1024];
        next[..8]
            .copy_from_slice(&(u64::from_le_bytes(n[..8].try_into().unwrap()) + 1).to_le_bytes());
        push((), next);
        Step::<()>::Go
    });
    let budget = resident().unwrap() + (256 << 20);
    // The node budget is only a backstop: were the limit never to stop it, the search ends
    // with `End::Budget` after about 1 GiB, and the test fails instead of running on.
    let out = Search::default()
        .limit(des_limit(budget, "nodes"))
        .max_nodes(Some(8 * EVERY))
        .run(&mut chain, [vec![0u8; 1024]]);
    let End::Limit(why) = out.end else {
        panic!("{:?}", out.end)
    };
    assert!(
        why.starts_with(&format!("memory budget of {budget} bytes exceeded after")),
        "{why}"
    );
    // Read every so many nodes, and twice at least: the first 65,536 nodes hold about
    // 128 MiB (node and visited copy), less than the slack.
    assert!(
        out.nodes >= 2 * EVERY && out.nodes % EVERY == 0,
        "{}",
        out.nodes
    );
}
