//! Named model families shared by the oracle's tests, its timing example and the peer
//! comparison script (issue 2's transfer line).

use des::Automaton;
use des::automaton::from_lists;

/// The transfer line of `machines` machines (issue 2): machine `i` is `I -s_i-> W -f_i-> I` with
/// `s_i` controllable and `I` initial and marked; between machines `i` and `i + 1` a one-slot
/// buffer `E -f_i-> F -s_{i+1}-> E` (`f_i` fills it, `s_{i+1}` empties it), `E` initial and
/// marked. Returned in line order `M1, B1, M2, B2, ..., M_n`; their `sync` is the plant times the
/// buffer specification. Ten machines give 524,288 reachable states and 2,883,584 transitions.
pub fn transfer_line(machines: usize) -> Vec<Automaton> {
    let mut out = Vec::with_capacity(2 * machines);
    for i in 1..=machines {
        let (s, f) = (format!("s{i}"), format!("f{i}"));
        out.push(from_lists(
            &format!("M{i}"),
            &[("I", &s, "W"), ("W", &f, "I")],
            &["I"],
            &["I"],
            &[&s],
        ));
        if i < machines {
            let next = format!("s{}", i + 1);
            out.push(from_lists(
                &format!("B{i}"),
                &[("E", &f, "F"), ("F", &next, "E")],
                &["E"],
                &["E"],
                &[&next],
            ));
        }
    }
    out
}
