//! Modules read from the module formats against libFAUDES (issue 13): the `.wmod` files of
//! `crates/cli/tests/data/` and random modules written to `.wmod` and CIF and read back. For
//! each, libFAUDES composes the components read (`Parallel`) and synthesizes the supervisor of
//! the plants under the specifications (`SupCon`), and compares both with ours on the original
//! components (marked and generated languages, counts).

use des::arbitrary::{Params, automaton};
use des::compose::sync;
use des::control::supcon;
use des::format::{cif, wmod};
use des::{Automaton, Component, Kind, Module};
use oracle::{Batch, Op, Oracle, Report};
use proptest::prelude::*;

mod common;
use common::{cases, draw, runner};

fn data(name: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../cli/tests/data")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn of_kind(m: &Module, kind: Kind) -> Automaton {
    sync(&m.of_kind(kind).collect::<Vec<_>>())
}

/// Pushes the composition of every component of `read`, and the supervisor of its plants under
/// its specifications when it has both, each compared with ours computed on `original`.
fn push(batch: &mut Batch, read: &Module, original: &Module) -> Vec<usize> {
    let inputs: Vec<&Automaton> = read.components().iter().map(|c| &c.automaton).collect();
    let ours: Vec<&Automaton> = original.components().iter().map(|c| &c.automaton).collect();
    let mut jobs = vec![
        batch
            .push_compared(Op::ParallelStats, &inputs, &sync(&ours))
            .unwrap(),
    ];
    let has = |m: &Module, k| m.of_kind(k).next().is_some();
    if has(read, Kind::Plant) && has(read, Kind::Spec) {
        let (plant, spec) = (of_kind(read, Kind::Plant), of_kind(read, Kind::Spec));
        let sup = supcon(
            &of_kind(original, Kind::Plant),
            &of_kind(original, Kind::Spec),
        )
        .expect("plant and spec over one pool");
        jobs.push(
            batch
                .push_compared(Op::SupCon, &[&plant, &spec], &sup)
                .unwrap(),
        );
    }
    jobs
}

#[test]
fn the_wmod_files_agree_with_libfaudes() {
    let Some(faudes) = Oracle::for_tests() else {
        return;
    };
    let mut batch = Batch::new("wmod-files").unwrap();
    let mut jobs = Vec::new();
    for file in ["factory.wmod", "breakdown.wmod"] {
        let m = wmod::parse(&data(file)).unwrap();
        jobs.extend(push(&mut batch, &m, &m));
    }
    let outcomes = faudes.run(&mut batch).unwrap();
    let counts: Vec<_> = jobs
        .iter()
        .map(|&j| (outcomes[j].states, outcomes[j].transitions))
        .collect();
    // factory: M1 || M2 || Buffer, its supervisor; breakdown: all five components, its
    // supervisor (the counts of crates/des/tests/formats.rs).
    let c = |s, t| (Some(s), Some(t));
    assert_eq!(counts, [c(8, 12), c(6, 8), c(8, 12), c(8, 13)]);
    let mut report = Report::new();
    for &j in &jobs {
        report.case();
        let o = &outcomes[j];
        report.check(j, o.marked_equal == Some(true), || {
            "marked languages differ".into()
        });
        report.check(j, o.generated_equal == Some(true), || {
            "generated languages differ".into()
        });
    }
    report.finish("wmod files", &mut batch);
}

/// Random deterministic modules (so that `SupCon` applies) of two to four components over the
/// whole pool (so that the specifications' events are the plants').
fn modules() -> impl Strategy<Value = Module> {
    let kinds = prop::sample::select(vec![Kind::Plant, Kind::Spec, Kind::Supervisor]);
    let params = Params {
        full_alphabet: true,
        ..Params::deterministic(4, 4)
    };
    prop::collection::vec((automaton(params), kinds), 2..=4).prop_map(|parts| {
        let components = parts
            .into_iter()
            .enumerate()
            .map(|(i, (a, kind))| Component {
                kind,
                automaton: a.with_name(format!("C{i}")),
            })
            .collect();
        Module::new("random", components).expect("one pool, distinct names")
    })
}

#[test]
fn random_modules_read_back_from_wmod_and_cif_agree_with_libfaudes() {
    let Some(faudes) = Oracle::for_tests() else {
        return;
    };
    let mut r = runner("modules");
    let mut batch = Batch::new("random-modules").unwrap();
    let mut jobs = Vec::new();
    // Each module gives two to four cases: its composition and (with a plant and a spec) its
    // supervisor, each read back from both formats.
    for _ in 0..cases().div_ceil(2) {
        let m = draw(&mut r, modules());
        let from_wmod = wmod::parse(&wmod::write(&m).unwrap()).unwrap();
        let from_cif = cif::parse(&cif::write(&m).unwrap(), m.name()).unwrap();
        jobs.extend(push(&mut batch, &from_wmod, &m));
        jobs.extend(push(&mut batch, &from_cif, &m));
    }
    let outcomes = faudes.run(&mut batch).unwrap();
    let mut report = Report::new();
    for &j in &jobs {
        report.case();
        let o = &outcomes[j];
        report.check(j, o.error.is_none(), || {
            format!("libFAUDES failed: {:?}", o.error)
        });
        report.check(j, o.marked_equal == Some(true), || {
            "marked languages differ".into()
        });
        report.check(j, o.generated_equal == Some(true), || {
            "generated languages differ".into()
        });
    }
    assert!(report.cases() >= cases(), "{} cases", report.cases());
    report.finish("random modules", &mut batch);
}
