//! State names for formats that need every state named, each name unique and of a given
//! syntax (Waters `.wmod`, DESUMA `.fsm`, CIF): the writers' one rule for anonymous, duplicate
//! and unwritable names.

use std::collections::HashSet;

use crate::automaton::Automaton;

/// One name per state: the state's own name when it is unique in `a` and `valid`, otherwise
/// `prefix` and the state's 1-based number (with `_` appended until it collides with nothing).
pub(crate) fn unique_state_names(
    a: &Automaton,
    prefix: &str,
    valid: impl Fn(&str) -> bool,
) -> Vec<String> {
    let mut count: std::collections::HashMap<&str, usize> = Default::default();
    for q in a.states() {
        if let Some(n) = a.state_name(q) {
            *count.entry(n).or_default() += 1;
        }
    }
    let keep = |n: &str| count.get(n) == Some(&1) && valid(n);
    let mut taken: HashSet<String> = a
        .states()
        .filter_map(|q| a.state_name(q).filter(|n| keep(n)).map(str::to_string))
        .collect();
    a.states()
        .map(|q| match a.state_name(q) {
            Some(n) if keep(n) => n.to_string(),
            _ => {
                let mut name = format!("{prefix}{}", q.index() + 1);
                while !taken.insert(name.clone()) {
                    name.push('_');
                }
                name
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alphabet::Alphabet;
    use crate::automaton::AutomatonBuilder;

    #[test]
    fn anonymous_duplicate_and_invalid_names_are_replaced_without_collisions() {
        let mut b = AutomatonBuilder::new("a", Alphabet::new());
        for n in [
            Some("x"),
            Some("x"),
            None,
            Some("s4"),
            Some("bad name"),
            Some("s3"),
        ] {
            b.add_state(n.map(str::to_string));
        }
        let names = unique_state_names(&b.build(), "s", |n| !n.contains(' '));
        assert_eq!(names, ["s1", "s2", "s3_", "s4", "s5", "s3"]);
    }
}
