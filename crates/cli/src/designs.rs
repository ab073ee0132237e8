//! Designs from automaton files (issue 17), for `verify` and `simulate`: reading the files a
//! scenario's `[design.NAME]` tables name and attaching them to the scenario
//! ([`attach_file_designs`]), and `verify --export`, the built-in designs' automata written in
//! the placeholder form a user edits ([`export`]).
//!
//! Every problem with a design's file is an [`InputError`] naming the file and, where the
//! event at fault can be found in it, the line.

use std::path::{Path, PathBuf};

use des::Automaton;
use formation::design::file::{FileDesign, Kind, Template, TemplateError, placeholder_form};
use formation::design::paper::{PAPER, Paper};
use formation::design::{Design as _, DesignName};
use formation::models::Names;
use formation::scenario::Scenario;

use crate::files::{self, InputError, split_selection};

/// Reads the files of every design from files that `scenario` (read from `path`) names in
/// `designs`, relative to the scenario's directory, and attaches them.
pub fn attach_file_designs(scenario: &mut Scenario, path: &Path) -> Result<(), InputError> {
    let dir = path.parent().unwrap_or(Path::new(""));
    let p = scenario
        .partition()
        .map_err(|e| InputError::new(path, e.to_string()))?;
    let tables: Vec<(String, formation::scenario::DesignFiles)> = scenario
        .file_designs()
        .map(|(name, files)| (name.to_string(), files.clone()))
        .collect();
    for (name, table) in tables {
        let pair = template(&dir.join(&table.pair_supervisor), Kind::Pair, &p)?;
        let module = table
            .follower_module
            .as_ref()
            .map(|m| template(&dir.join(m), Kind::Module, &p))
            .transpose()?;
        let design = FileDesign::new(&name, pair, module)
            .map_err(|e| InputError::new(path, format!("[design.{name}]: {e}")))?;
        scenario
            .attach(&name, Paper::from_files(design))
            .map_err(|e| InputError::new(path, e.to_string()))?;
    }
    Ok(())
}

/// Reads `path` (any format `des` reads, `FILE#NAME` for a module's component) as a template of
/// `kind`.
fn template(path: &Path, kind: Kind, p: &formation::Partition) -> Result<Template, InputError> {
    let a = files::load(path)?;
    Template::new(kind, a, p).map_err(|e| {
        let (file, _) = split_selection(path);
        let line = std::fs::read_to_string(&file)
            .ok()
            .and_then(|text| line_of(&text, &e));
        InputError {
            file,
            line,
            message: e.message,
        }
    })
}

/// The 1-based line of `text` where the error's event is written (for a nondeterministic
/// state, the line that also names the state and its second successor), if it can be found.
fn line_of(text: &str, e: &TemplateError) -> Option<usize> {
    let event = e.event.as_deref()?;
    let lines: Vec<&str> = text.lines().collect();
    let with_all = |extra: &[&str]| {
        lines
            .iter()
            .position(|l| has_token(l, event) && extra.iter().all(|x| has_token(l, x)))
    };
    let near: Vec<&str> = e.near.iter().map(String::as_str).collect();
    with_all(&near).or_else(|| with_all(&[])).map(|i| i + 1)
}

/// Whether `line` contains `token` standing alone (not as part of a longer event name).
fn has_token(line: &str, token: &str) -> bool {
    let part = |c: char| c.is_alphanumeric() || "_+-{}".contains(c);
    line.match_indices(token).any(|(i, _)| {
        let before = line[..i].chars().next_back();
        let after = line[i + token.len()..].chars().next();
        !before.is_some_and(part) && !after.is_some_and(part)
    })
}

/// The files `verify --export DIR` writes for a scenario: the paper's `K_C` (pair template,
/// `K_C.gen`), its module `K_Fk` (`K_F.gen`) and its local supervisors `A_C1`, `A_C2`
/// (`A_C1.gen`, `A_C2.gen`), all in placeholder form over the scenario's partition; when the
/// scenario names the synthesized design, its local supervisors `P_k(K)` of every formation
/// (`synthesized-<formation>-P<k>.gen`, over the scenario's own event names). The corrected
/// design's local supervisors are rules, not automata, and a design from files is its files.
/// Rendered, not written: the caller writes them all or none.
pub fn export(scenario: &Scenario, dir: &Path) -> Result<Vec<(PathBuf, String)>, InputError> {
    let p = scenario
        .partition()
        .map_err(|e| InputError::new(dir, e.to_string()))?;
    let names = Names::new(2);
    let kc = PAPER.kc(&names, 0, 1, &p);
    let mut automata: Vec<(&str, Automaton, Kind)> = vec![
        ("K_C", kc.with_name("K_C{k}{l}"), Kind::Pair),
        (
            "K_F",
            PAPER.module(&names, 0, &p).automaton.with_name("K_F{k}"),
            Kind::Module,
        ),
    ];
    // The local supervisors do not depend on where the followers start (only their plants
    // `G_k` do, which are not exported).
    let outer = p
        .regions()
        .last()
        .ok_or_else(|| InputError::new(dir, "the partition has no region"))?;
    let geometry = scenario
        .geometry(&scenario.formations[0])
        .map_err(|e| InputError::new(dir, e.to_string()))?;
    let locals = PAPER
        .local_supervisors(&geometry, &[outer, outer])
        .map_err(|e| InputError::new(dir, e.to_string()))?;
    for (k, local) in locals.into_iter().enumerate() {
        let name = ["A_C1", "A_C2"][k];
        let a = local
            .automata
            .into_iter()
            .find(|a| a.name() == name)
            .ok_or_else(|| InputError::new(dir, format!("no local supervisor {name}")))?;
        automata.push((name, a.with_name(["A_C{k}", "A_C{l}"][k]), Kind::Pair));
    }
    let mut out = Vec::new();
    if scenario.designs.contains(&DesignName::Synthesized) {
        out.extend(synthesized_locals(scenario, dir)?);
    }
    for (file, a, kind) in automata {
        let path = dir.join(format!("{file}.gen"));
        let t = placeholder_form(&a, kind, &p).ok_or_else(|| {
            InputError::new(
                &path,
                format!(
                    "{} has an event outside the placeholder vocabulary",
                    a.name()
                ),
            )
        })?;
        out.push((path.clone(), files::render(&t, &path)?));
    }
    Ok(out)
}

/// The synthesized design's local supervisors of every formation, `synthesized-<formation>-
/// P<k>.gen`: automata over the events each follower observes, one initial state per initial
/// tuple (docs/synthesis.md, "Decentralization").
fn synthesized_locals(
    scenario: &Scenario,
    dir: &Path,
) -> Result<Vec<(PathBuf, String)>, InputError> {
    let mut out = Vec::new();
    for f in &scenario.formations {
        let g = scenario
            .geometry(f)
            .map_err(|e| InputError::new(dir, e.to_string()))?;
        let (_, automata) = formation::decentralize::export(&g, &checker::Config::default())
            .map_err(|e| InputError::new(dir, format!("formation '{}': {e}", f.name)))?;
        for (k, a) in automata.into_iter().enumerate() {
            let path = dir.join(format!("synthesized-{}-P{}.gen", f.name, k + 1));
            out.push((path.clone(), files::render(&a, &path)?));
        }
    }
    Ok(out)
}

/// The design named `word` on the command line: a built-in one, or one of the scenario's
/// designs from files.
pub fn named(scenario: &Scenario, word: &str) -> Result<DesignName, String> {
    let d = DesignName::from_word(word);
    match &d {
        DesignName::File(_) if !scenario.designs.contains(&d) => Err(format!(
            "unknown design '{word}' (known: paper, corrected, synthesized{})",
            scenario
                .file_designs()
                .map(|(n, _)| format!(", {n}"))
                .collect::<String>()
        )),
        _ => Ok(d),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_stand_alone() {
        assert!(has_token("\"q0\" \"R_{k}{l}\" \"q1\"", "R_{k}{l}"));
        assert!(!has_token("\"q0\" \"Clr_{k}{l}\" \"q1\"", "R_{k}{l}"));
        assert!(!has_token("Ct+_{k} Ct-_{k}", "Ct_{k}"));
        assert!(has_token("C0_{k}", "C0_{k}"));
    }
}
