//! `des info FILE`: the size and shape of an automaton, or of each component of a module.

use std::path::PathBuf;

use serde_json::Value;

use des::Module;
use des::reach::{accessible_mask, coaccessible_mask};

use super::Ctx;
use crate::{files, report};

/// Arguments of `des info`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The automaton or module (any format; FILE#NAME selects one component).
    pub file: PathBuf,
}

/// Prints name, states, events (controllable, unobservable), transitions, initial, marked,
/// accessible and coaccessible states, and whether the automaton is deterministic (and where
/// not). A file without an initial state is accepted here. A module file (`.wmod`, `.cif`)
/// without a `#NAME` selection prints its components instead ([`module_info`]).
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    let (path, selected) = files::split_selection(&args.file);
    if selected.is_none() && files::format_of(&path)?.is_module() {
        return module_info(&files::load_module(&args.file)?, ctx);
    }
    let a = files::load(&args.file)?;
    let ab = a.alphabet();
    let controllable = ab.ids().filter(|&e| ab.is_controllable(e)).count();
    let unobservable = ab.ids().filter(|&e| !ab.is_observable(e)).count();
    let accessible = accessible_mask(&a).iter().filter(|&&x| x).count();
    let coaccessible = coaccessible_mask(&a).iter().filter(|&&x| x).count();
    let nondeterminism = a.nondeterminism();
    let mut v = report::counts_json(&a);
    let obj = v.as_object_mut().expect("counts_json makes an object");
    obj.insert("controllable".into(), controllable.into());
    obj.insert("unobservable".into(), unobservable.into());
    obj.insert("accessible".into(), accessible.into());
    obj.insert("coaccessible".into(), coaccessible.into());
    obj.insert(
        "nondeterminism".into(),
        nondeterminism.clone().map_or(Value::Null, Value::from),
    );
    let text = format!(
        "name: {}\nstates: {}\nevents: {} ({controllable} controllable, {unobservable} unobservable)\n\
         transitions: {}\ninitial: {}\nmarked: {}\naccessible: {accessible}\ncoaccessible: {coaccessible}\n\
         deterministic: {}\n",
        a.name(),
        a.num_states(),
        ab.len(),
        a.num_transitions(),
        a.initial().len(),
        a.num_marked(),
        match &nondeterminism {
            None => "yes".to_string(),
            Some(why) => format!("no ({why})"),
        }
    );
    ctx.emit(&text, &v)
}

/// The columns of the module table, as named in its JSON.
const COLUMNS: [&str; 5] = ["states", "events", "transitions", "initial", "marked"];

/// Prints a module: its name and, per component, the name, kind and counts, as a table or as
/// `{"name", "components": [{"name", "kind", "states", "events", "transitions", "initial",
/// "marked"}]}`.
pub fn module_info(m: &Module, ctx: &Ctx) -> anyhow::Result<()> {
    let rows: Vec<(String, &str, [usize; 5])> = m
        .components()
        .iter()
        .map(|c| {
            let a = &c.automaton;
            let counts = [
                a.num_states(),
                a.alphabet().len(),
                a.num_transitions(),
                a.initial().len(),
                a.num_marked(),
            ];
            (c.name().to_string(), c.kind.as_str(), counts)
        })
        .collect();
    let components: Vec<Value> = rows
        .iter()
        .map(|(name, kind, counts)| {
            let mut v = serde_json::json!({"name": name, "kind": kind});
            let obj = v.as_object_mut().expect("an object");
            for (k, n) in COLUMNS.iter().zip(counts) {
                obj.insert((*k).into(), (*n).into());
            }
            v
        })
        .collect();
    let value = serde_json::json!({"name": m.name(), "components": components});
    let width = rows
        .iter()
        .map(|r| r.0.chars().count())
        .chain(["component".len()])
        .max()
        .unwrap_or(0);
    let widths: Vec<usize> = (0..COLUMNS.len())
        .map(|i| {
            rows.iter()
                .map(|r| r.2[i].to_string().len())
                .chain([COLUMNS[i].len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut text = format!(
        "module: {}\n{:<width$}  {:<10}",
        m.name(),
        "component",
        "kind"
    );
    for (c, w) in COLUMNS.iter().zip(&widths) {
        text.push_str(&format!("  {c:>w$}"));
    }
    text.push('\n');
    for (name, kind, counts) in &rows {
        text.push_str(&format!("{name:<width$}  {kind:<10}"));
        for (n, w) in counts.iter().zip(&widths) {
            text.push_str(&format!("  {n:>w$}"));
        }
        text.push('\n');
    }
    ctx.emit(&text, &value)
}
