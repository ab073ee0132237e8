//! `des supcon PLANT SPEC -o OUT`, or `des supcon MODULE -o OUT`: the supremal controllable
//! nonblocking sublanguage (the supervisor of the paper's Lemma 1). A module gives the
//! composition of its plants and that of its specifications (issue 13).

use std::path::PathBuf;

use serde_json::Value;

use des::compose::{ComposeOptions, sync_with};
use des::control::supcon_with;
use des::{Automaton, DesError, Kind};

use super::Ctx;
use crate::budget::{BudgetArgs, Stopped};
use crate::files::{self, InputError};

/// Arguments of `des supcon`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The plant (deterministic); its flags decide which events are controllable. Without SPEC,
    /// a module whose plants and specifications (by kind) are composed.
    pub plant: PathBuf,
    /// The specification (deterministic); plant events it lacks are unconstrained (self-loops).
    pub spec: Option<PathBuf>,
    /// The output file (.gen, .json, .fsm, .wmod, .cif or .dot).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The bounds of the compositions and of the closed loop.
    #[command(flatten)]
    pub budget: BudgetArgs,
}

impl Args {
    /// What the command builds, naming its input files.
    fn what(&self) -> String {
        match &self.spec {
            Some(spec) => format!(
                "the supervisor of {} and {}",
                self.plant.display(),
                spec.display()
            ),
            None => format!("the supervisor of {}", self.plant.display()),
        }
    }
}

/// The composition of a module's components of one kind; a module without such a component is
/// bad input; a limit stops it with [`Stopped`].
fn compose_kind(
    args: &Args,
    automata: &[Automaton],
    kind: Kind,
    named: &ComposeOptions,
) -> anyhow::Result<Automaton> {
    if automata.is_empty() {
        return Err(InputError::new(
            &args.plant,
            format!(
                "the module has no component of kind {kind} (supcon MODULE needs a plant and a spec)"
            ),
        )
        .into());
    }
    sync_with(&automata.iter().collect::<Vec<_>>(), named).map_err(|e| {
        let what = format!("the composition of the {kind}s of {}", args.plant.display());
        Stopped::or_error(what, e)
    })
}

/// The plant and the specification: two files, or one module by kinds.
fn operands(args: &Args, named: &ComposeOptions) -> anyhow::Result<(Automaton, Automaton)> {
    if let Some(spec) = &args.spec {
        return Ok((
            files::load_deterministic(&args.plant)?,
            files::load_deterministic(spec)?,
        ));
    }
    let module = files::load_module(&args.plant)?;
    let mut parts = [Vec::new(), Vec::new()];
    for c in module.components() {
        let a = files::load_operand_of(&args.plant, c.automaton.clone())?;
        a.require_deterministic()
            .map_err(|e| InputError::from_des(&args.plant, e))?;
        match c.kind {
            Kind::Plant => parts[0].push(a),
            Kind::Spec => parts[1].push(a),
            Kind::Supervisor | Kind::Property => {}
        }
    }
    Ok((
        compose_kind(args, &parts[0], Kind::Plant, named)?,
        compose_kind(args, &parts[1], Kind::Spec, named)?,
    ))
}

/// Writes the trim supervisor, states named `plant|spec` (a `SUPERVISOR` component in `.wmod`
/// and `.cif`); an empty result (no state) means no nonblocking supervisor exists. A limit stops
/// the compositions or the closed loop with [`Stopped`].
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_output(&args.output)?;
    let budget = args.budget.budget("states");
    let named = ComposeOptions {
        name_states: true,
        max_states: budget.max_states,
        limit: budget.limit,
    };
    let (plant, spec) = operands(args, &named)?;
    let spec_file = args.spec.as_ref().unwrap_or(&args.plant);
    let result = supcon_with(&plant, &spec, &named).map_err(|e| match e {
        // The only input problem left after loading is an event of the spec the plant lacks.
        e @ DesError::Invalid(_) => InputError::from_des(spec_file, e).into(),
        other => Stopped::or_error(args.what(), other),
    })?;
    let exists = result.num_states() > 0;
    ctx.save_and_report_as(
        &result,
        Kind::Supervisor,
        &args.output,
        &[("supervisor_exists", Value::Bool(exists))],
    )
}
