//! Closed loops of four and five followers, on the narrowest packed state that holds them
//! (two words, [`checker::Wide`], except the corrected design of four followers, whose Rust
//! pair supervisors are small enough for one): pinned counts, one test per obligation-6
//! property with its witness replayed on the model, obligation 5 of the corrected design, the
//! graph-free searches against the stored graph, and the wide packing of a closed loop that fits
//! 64 bits against its `u64` packing.

use checker::{Config, Counterexample, Model, Packed, Report, Wide};
use std::sync::OnceLock;

use des::Verdict;
use formation::closedloop::{AnyClosedLoop, ClosedLoop, PairSupervisor, all_safe_tuples};
use formation::design::DesignName as Design;
use formation::obligations::check_closed_loop;
use formation::{Geometry, Partition, Point, with_width};

/// `n` followers on a line, 40 m apart, each with 2 rings of 10 m and 3 sectors (6 regions):
/// the largest region is 34.6 m across, so d_alarm = 37 m and d_safe = 1 m are valid; the
/// outer rings of neighbours touch (collision pairs exist) and first circles are 20 m apart
/// (alarms are raised in the formation too).
fn line(n: usize) -> Geometry {
    let p = Partition::new(20.0, 3, 4).unwrap();
    assert!(37.0 - 1.0 > p.max_diameter());
    let offsets = (0..n).map(|k| Point::new(40.0 * k as f64, 0.0)).collect();
    Geometry::new(p, offsets, 1.0, 37.0)
}

fn any(n: usize, design: Design) -> AnyClosedLoop {
    let g = line(n);
    let initial = all_safe_tuples(&g);
    design
        .builtin()
        .expect("a built-in design")
        .closed_loop(g, &initial)
        .unwrap()
}

/// The supervisor of every pair of a pairwise design.
fn pair_supervisors(design: Design, g: &Geometry) -> Vec<PairSupervisor> {
    design
        .builtin()
        .expect("a built-in design")
        .pair_supervisors(g)
        .expect("a pairwise design")
}

/// The verdict of an obligation-6 property in a report.
fn verdict<'r, S>(r: &'r Report<S>, name: &str) -> &'r Verdict<Counterexample<S>> {
    match name {
        "deadlock-free" => &r.deadlock,
        "nonblocking" => r.nonblocking.as_ref().unwrap(),
        "convergence" => r.convergence.as_ref().unwrap(),
        other => r.invariant(other).unwrap(),
    }
}

/// Replays a witness on the model: it starts in an initial state, every step is one of the
/// model's transitions, and its end shows what `name` says is wrong there.
fn replay<S: Packed>(cl: &ClosedLoop<S>, name: &str, c: &Counterexample<S>) {
    assert!(cl.initial_states().contains(&c.raw_states[0]));
    let mut out = Vec::new();
    for (k, &l) in c.raw_labels.iter().enumerate() {
        out.clear();
        cl.successors(c.raw_states[k], &mut out);
        assert!(
            out.contains(&(l, c.raw_states[k + 1])),
            "step {k} of {name}"
        );
    }
    let last = *c.raw_states.last().unwrap();
    out.clear();
    cl.successors(last, &mut out);
    match name {
        "collision-free" => assert!(cl.collision(last).is_some()),
        "deadlock-free" => assert!(out.is_empty()),
        "nonblocking" => assert!(!cl.is_marked(last)),
        "convergence" => {
            let at = c.loop_start.expect("a lasso");
            assert_eq!(c.raw_states[at], last);
            assert!(c.raw_states[at..].iter().all(|&s| !cl.is_marked(s)));
        }
        other => panic!("no property {other}"),
    }
}

/// Runs obligation 6 on the graph-free searches and on the stored graph: both must give the
/// same verdicts and witnesses. Returns the report and a printable summary.
fn run<S: Packed>(cl: &ClosedLoop<S>) -> (Report<S>, String) {
    let r = check_closed_loop(cl, 2, None, None).unwrap();
    let stored = checker::Checker::new(cl)
        .config(Config {
            threads: 1,
            stored_graph: true,
            ..Config::default()
        })
        .nonblocking()
        .convergence(cl.hover_labels())
        .run()
        .unwrap();
    for name in ["deadlock-free", "nonblocking", "convergence"] {
        assert_eq!(
            format!("{:?}", verdict(&r, name)),
            format!("{:?}", verdict(&stored, name)),
            "{name}"
        );
    }
    let mut summary = format!(
        "{} words, {} states, {} transitions",
        cl.composition().words(),
        r.stats.states,
        r.stats.transitions
    );
    for name in [
        "collision-free",
        "deadlock-free",
        "nonblocking",
        "convergence",
    ] {
        let v = verdict(&r, name);
        summary += &match v {
            Verdict::Violated(c) => {
                replay(cl, name, c);
                format!(", {name} violated ({} events)", c.len())
            }
            v => format!(", {name} {}", v.word()),
        };
    }
    (r, summary)
}

/// The summaries of the four- and five-follower closed loops, computed once
/// for all the tests below.
fn results() -> &'static [(usize, Design, String)] {
    static RESULTS: OnceLock<Vec<(usize, Design, String)>> = OnceLock::new();
    RESULTS.get_or_init(|| {
        [
            (4, Design::Paper),
            (4, Design::Corrected),
            (5, Design::Corrected),
        ]
        .into_iter()
        .map(|(n, design)| {
            let cl = any(n, design.clone());
            (n, design, with_width!(&cl, cl => run(cl).1))
        })
        .collect()
    })
}

/// The part of a summary about `what` (the comma-separated item that starts with it, or
/// the first three items for the counts).
fn part(summary: &str, what: &str) -> String {
    let items: Vec<&str> = summary.split(", ").collect();
    if what == "counts" {
        return items[..3].join(", ");
    }
    items
        .iter()
        .find(|i| i.starts_with(what))
        .expect("in the summary")
        .to_string()
}

/// Checks `what` of each closed loop (4 paper, 4 corrected, 5 corrected; five followers under
/// the paper's design take 2,852,740 states, too many for a test).
fn check(what: &str, expected: [&str; 3]) {
    let got: Vec<String> = results().iter().map(|(_, _, s)| part(s, what)).collect();
    assert_eq!(got, expected, "{what}");
}

#[test]
fn pinned_counts_of_four_and_five_followers() {
    check(
        "counts",
        [
            "2 words, 121460 states, 611876 transitions",
            "1 words, 18488 states, 91898 transitions",
            "2 words, 225964 states, 1426620 transitions",
        ],
    );
}

#[test]
fn collision_free() {
    check(
        "collision-free",
        [
            "collision-free violated (6 events)",
            "collision-free holds",
            "collision-free holds",
        ],
    );
}

#[test]
fn deadlock_free() {
    check(
        "deadlock-free",
        [
            "deadlock-free holds",
            "deadlock-free holds",
            "deadlock-free holds",
        ],
    );
}

#[test]
fn nonblocking() {
    check(
        "nonblocking",
        [
            "nonblocking violated (0 events)",
            "nonblocking holds",
            "nonblocking holds",
        ],
    );
}

#[test]
fn convergence() {
    check(
        "convergence",
        [
            "convergence violated (10 events)",
            "convergence holds",
            "convergence holds",
        ],
    );
}

/// Three followers fit 64 bits: the wide packing explores the same states and finds the same
/// verdicts and witnesses.
#[test]
fn the_wide_packing_of_three_followers_agrees_with_the_u64_one() {
    let g = line(3);
    let initial = all_safe_tuples(&g);
    for design in [Design::Paper, Design::Corrected] {
        let sups = pair_supervisors(design, &g);
        let narrow = ClosedLoop::new(g.clone(), sups.clone(), &initial).unwrap();
        let wide = ClosedLoop::<Wide<2>>::new_packed(g.clone(), sups, &initial).unwrap();
        let (a, sa) = run(&narrow);
        let (b, sb) = run(&wide);
        assert_eq!(sa.replace("1 words", "_"), sb.replace("1 words", "_"));
        for name in [
            "collision-free",
            "deadlock-free",
            "nonblocking",
            "convergence",
        ] {
            let show = |v: &Verdict<Counterexample<_>>| match v {
                Verdict::Violated(c) => c.to_string(),
                v => v.word().to_string(),
            };
            assert_eq!(show(verdict(&a, name)), {
                match verdict(&b, name) {
                    Verdict::Violated(c) => c.to_string(),
                    v => v.word().to_string(),
                }
            });
        }
    }
}

/// Obligation 5 of the corrected design at any width: four followers (one word, 12 local
/// supervisors of radix 12 in one word) and five (two words, 20 local supervisors in two: 17 to a
/// word) fly their local supervisors exactly like `K_C'`, one pair per closed-loop state; with
/// the paper's sharing, which hides the other's commands, the five differ.
#[test]
fn bisimilar() {
    use formation::closedloop::lockstep_locals;
    use formation::split::Sharing;
    for (n, states) in [(4, 18_488), (5, 225_964)] {
        let cl = any(n, Design::Corrected);
        let (v, pairs, _) =
            with_width!(&cl, c => lockstep_locals(c, &Sharing::moves, None)).unwrap();
        assert!(v.holds(), "{n} followers: {v:?}");
        assert_eq!(pairs, states, "{n} followers");
    }
    let cl = any(5, Design::Corrected);
    let (v, _, _) = with_width!(&cl, c => lockstep_locals(c, &Sharing::paper, None)).unwrap();
    let Verdict::Violated(d) = v else {
        panic!("the paper's sharing flew like K_C': {v:?}")
    };
    assert!(d.detail.contains("only the local supervisors"), "{d:?}");
}
