//! `des supcon PLANT SPEC -o OUT`: the supremal controllable nonblocking sublanguage (the
//! supervisor of the paper's Lemma 1).

use std::path::PathBuf;

use serde_json::Value;

use des::DesError;
use des::compose::ComposeOptions;
use des::control::supcon_with;

use super::Ctx;
use crate::files::{self, InputError};

/// Arguments of `des supcon`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The plant (deterministic); its flags decide which events are controllable.
    pub plant: PathBuf,
    /// The specification (deterministic); plant events it lacks are unconstrained (self-loops).
    pub spec: PathBuf,
    /// The output file (.gen, .json or .dot).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Writes the trim supervisor, states named `plant|spec`; an empty result (no state) means no
/// nonblocking supervisor exists.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_output(&args.output)?;
    let plant = files::load_deterministic(&args.plant)?;
    let spec = files::load_deterministic(&args.spec)?;
    let options = ComposeOptions {
        name_states: true,
        max_states: None,
    };
    let result = supcon_with(&plant, &spec, &options).map_err(|e| match e {
        // The only input problem left after loading is an event of the spec the plant lacks.
        e @ DesError::Invalid(_) => InputError::from_des(&args.spec, e).into(),
        other => anyhow::Error::from(other),
    })?;
    let exists = result.num_states() > 0;
    ctx.save_and_report(
        &result,
        &args.output,
        &[("supervisor_exists", Value::Bool(exists))],
    )
}
