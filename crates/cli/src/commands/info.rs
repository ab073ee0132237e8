//! `des info FILE`: the size and shape of an automaton.

use std::path::PathBuf;

use serde_json::Value;

use des::reach::{accessible_mask, coaccessible_mask};

use super::Ctx;
use crate::{files, report};

/// Arguments of `des info`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The automaton (.gen or .json).
    pub file: PathBuf,
}

/// Prints name, states, events (controllable, unobservable), transitions, initial, marked,
/// accessible and coaccessible states, and whether the automaton is deterministic (and where
/// not). A file without an initial state is accepted here.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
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
