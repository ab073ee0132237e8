//! Known answers: the oracle's own operations on textbook cases (so that a broken Python side
//! cannot pass the differential tests by agreeing on nonsense), and the transfer line's pinned
//! counts, ours and libFAUDES's.

use des::automaton::from_lists;
use des::families::machine;
use des::{Automaton, compose::sync, nonblocking::is_nonblocking};
use oracle::models::transfer_line;
use oracle::{Batch, Op, Oracle, Outcome};

fn run(faudes: &Oracle, batch: &mut Batch) -> Vec<Outcome> {
    faudes
        .run(batch)
        .unwrap_or_else(|e| panic!("oracle run failed: {e}"))
}

#[test]
fn ten_machine_transfer_line_has_pinned_counts() {
    let line = transfer_line(10);
    assert_eq!(line.len(), 19);
    let refs: Vec<&Automaton> = line.iter().collect();
    let product = sync(&refs);
    assert_eq!(product.num_states(), 524_288);
    assert_eq!(product.num_transitions(), 2_883_584);
    assert!(is_nonblocking(&product).holds());
}

#[test]
fn short_transfer_lines_agree_with_libfaudes() {
    let Some(faudes) = Oracle::for_tests() else {
        return;
    };
    let mut batch = Batch::new("transfer-line").unwrap();
    let mut ours = Vec::new();
    for n in 1..=6 {
        let line = transfer_line(n);
        let refs: Vec<&Automaton> = line.iter().collect();
        let product = sync(&refs);
        batch
            .push_compared(Op::ParallelStats, &refs, &product)
            .unwrap();
        ours.push(product);
    }
    for (n, (o, product)) in run(&faudes, &mut batch).iter().zip(&ours).enumerate() {
        let n = n + 1;
        assert_eq!(o.error, None);
        // 2^(2n - 1) states: every machine and every buffer in either state.
        assert_eq!(o.states, Some(1 << (2 * n - 1)), "{n} machines");
        assert_eq!(o.states, Some(product.num_states()), "{n} machines");
        assert_eq!(
            o.transitions,
            Some(product.num_transitions()),
            "{n} machines"
        );
        assert_eq!(o.result, Some(true), "{n} machines: nonblocking");
        assert_eq!(o.marked_equal, Some(true), "{n} machines");
        assert_eq!(o.generated_equal, Some(true), "{n} machines");
    }
}

#[test]
fn small_factory_supervisor_has_six_states_and_eight_transitions() {
    let Some(faudes) = Oracle::for_tests() else {
        return;
    };
    let plant = sync(&[&machine(1), &machine(2)]);
    let buffer = from_lists(
        "B",
        &[("E", "f1", "F"), ("F", "s2", "E")],
        &["E"],
        &["E"],
        &[],
    );
    let mut batch = Batch::new("factory").unwrap();
    batch.push(Op::SupCon, &[&plant, &buffer]).unwrap();
    batch.push(Op::IsControllable, &[&plant, &buffer]).unwrap();
    let o = run(&faudes, &mut batch);
    assert_eq!((o[0].states, o[0].transitions), (Some(6), Some(8)));
    let sup = o[0].output.as_ref().expect("SupCon writes its result");
    assert_eq!((sup.num_states(), sup.num_transitions()), (6, 8));
    // The buffer alone lets machine 1 finish into a full buffer: not controllable.
    assert_eq!(o[1].result, Some(false));
}

#[test]
fn oracle_operations_give_textbook_answers() {
    let Some(faudes) = Oracle::for_tests() else {
        return;
    };
    // The choice counterexample of issue 3: a and b from the initial state, nothing after.
    let choice = from_lists(
        "choice",
        &[("0", "a", "1"), ("0", "b", "2")],
        &["0"],
        &["1", "2"],
        &[],
    );
    let diamond = from_lists(
        "diamond",
        &[
            ("0", "a", "1"),
            ("0", "b", "2"),
            ("1", "b", "3"),
            ("2", "a", "3"),
        ],
        &["0"],
        &["3"],
        &[],
    );
    let blocking = from_lists(
        "blocking",
        &[("0", "a", "1"), ("0", "b", "2")],
        &["0"],
        &["1"],
        &[],
    );
    let nfa = from_lists(
        "nfa",
        &[("0", "a", "1"), ("0", "a", "2"), ("2", "b", "0")],
        &["0"],
        &["1"],
        &[],
    );
    let agents = vec![vec!["a".to_string()], vec!["b".to_string()]];
    let mut batch = Batch::new("textbook").unwrap();
    batch
        .push(Op::DecomposableDirect(agents.clone()), &[&choice])
        .unwrap();
    batch
        .push(Op::DecomposableDirect(agents), &[&diamond])
        .unwrap();
    batch.push(Op::IsNonblocking, &[&blocking]).unwrap();
    batch.push(Op::IsNonblocking, &[&diamond]).unwrap();
    batch
        .push(Op::LanguageEquality, &[&diamond, &diamond])
        .unwrap();
    batch
        .push(Op::LanguageEquality, &[&choice, &blocking])
        .unwrap();
    batch
        .push(Op::LanguageInclusion, &[&blocking, &choice])
        .unwrap();
    batch.push(Op::Deterministic, &[&nfa]).unwrap();
    batch
        .push(Op::Project(vec!["a".into()]), &[&diamond])
        .unwrap();
    batch.push(Op::StateMin, &[&diamond]).unwrap();
    batch.push(Op::Product, &[&choice, &diamond]).unwrap();
    let o = run(&faudes, &mut batch);
    assert!(o.iter().all(|x| x.error.is_none()), "{o:?}");
    // Choice: the team can do ab, A cannot.
    assert_eq!((o[0].result, o[0].generated), (Some(false), Some(false)));
    assert_eq!((o[1].result, o[1].generated), (Some(true), Some(true)));
    assert_eq!(o[2].result, Some(false));
    assert_eq!(o[3].result, Some(true));
    assert_eq!(o[4].result, Some(true));
    // Same generated language {e, a, b}, different marked languages {a, b} and {a}.
    assert_eq!((o[5].result, o[5].generated), (Some(false), Some(true)));
    assert_eq!((o[6].result, o[6].generated), (Some(true), Some(true)));
    // {0} -a-> {1,2} -b-> {0}: two subsets.
    assert_eq!((o[7].states, o[7].deterministic), (Some(2), Some(true)));
    assert_eq!((o[8].states, o[8].transitions), (Some(2), Some(1)));
    // The diamond is minimal: 4 states, 4 transitions.
    assert_eq!((o[9].states, o[9].transitions), (Some(4), Some(4)));
    // Product: a or b, then nothing shared (choice is stuck), 3 states.
    assert_eq!((o[10].states, o[10].transitions), (Some(3), Some(2)));
}

#[test]
fn comparison_detects_a_wrong_result() {
    let Some(faudes) = Oracle::for_tests() else {
        return;
    };
    let a = from_lists("a", &[("0", "a", "1")], &["0"], &["1"], &[]);
    let b = from_lists("b", &[("0", "b", "1")], &["0"], &["1"], &[]);
    let right = sync(&[&a, &b]);
    let mut batch = Batch::new("wrong").unwrap();
    batch
        .push_compared(Op::Parallel, &[&a, &b], &right)
        .unwrap();
    // Same generated language as the parallel composition's, but only "ab" marked, not "ba".
    let wrong = from_lists(
        "wrong",
        &[
            ("0", "a", "1"),
            ("1", "b", "2"),
            ("0", "b", "3"),
            ("3", "a", "4"),
        ],
        &["0"],
        &["2"],
        &[],
    );
    batch
        .push_compared(Op::Parallel, &[&a, &b], &wrong)
        .unwrap();
    batch.push_compared(Op::Parallel, &[&a, &b], &a).unwrap();
    let o = run(&faudes, &mut batch);
    assert_eq!(
        (o[0].marked_equal, o[0].generated_equal),
        (Some(true), Some(true))
    );
    assert_eq!(
        (o[1].marked_equal, o[1].generated_equal),
        (Some(false), Some(true))
    );
    assert_eq!(
        (o[2].marked_equal, o[2].generated_equal),
        (Some(false), Some(false))
    );
}

/// A batch kept before a successful run keeps its files; one not kept loses them when dropped.
#[test]
fn a_successful_run_keeps_the_files_of_a_kept_batch_only() {
    let Some(faudes) = Oracle::for_tests() else {
        return;
    };
    let a = machine(1);
    let mut dirs = Vec::new();
    for keep in [true, false] {
        let mut batch = Batch::new("keep").unwrap();
        batch.push(Op::ParallelStats, &[&a]).unwrap();
        if keep {
            batch.keep();
        }
        run(&faudes, &mut batch);
        dirs.push(batch.dir().to_path_buf());
    }
    assert!(dirs[0].exists(), "the kept batch's files are gone");
    assert!(!dirs[1].exists(), "the other batch's files stayed");
    std::fs::remove_dir_all(&dirs[0]).unwrap();
}
