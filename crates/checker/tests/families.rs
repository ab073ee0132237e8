//! Pinned state and transition counts of the named families (STYLE.md, after stateright).

use checker::families::{Grid, philosophers, transfer_line};
use checker::{Checker, Composition};

fn composition(automata: &[des::Automaton]) -> Composition {
    Composition::of(&automata.iter().collect::<Vec<_>>()).expect("composes")
}

#[test]
fn transfer_line_of_ten_machines() {
    let model = composition(&transfer_line(10));
    for threads in [1, 2] {
        let r = model
            .checker()
            .threads(threads)
            .nonblocking()
            .run()
            .unwrap();
        assert_eq!(r.stats.states, 524_288);
        assert_eq!(r.stats.transitions, 2_883_584);
        assert!(r.stats.dense);
        assert!(r.deadlock.holds());
        assert!(r.nonblocking.unwrap().holds());
    }
}

#[test]
fn dining_philosophers_deadlock_when_all_hold_the_left_fork() {
    let model = composition(&philosophers(5));
    let r = model.checker().threads(2).nonblocking().run().unwrap();
    assert_eq!((r.stats.states, r.stats.transitions), (82, 265));
    let w = r.deadlock.witness().expect("deadlock");
    assert_eq!(w.len(), 5);
    assert!(w.events.iter().all(|e| e.starts_with('l')));
    let nb = r.nonblocking.unwrap();
    assert_eq!(nb.witness().unwrap().len(), 5);
}

#[test]
fn small_grid() {
    let g = Grid::new(2, 3, 4, 2);
    let r = Checker::new(&g).threads(2).run().unwrap();
    assert_eq!(r.stats.states, g.placements());
    assert_eq!(r.stats.transitions, 4_576);
}
