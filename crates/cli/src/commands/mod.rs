//! The subcommands of `des`, one module each: every module has one clap `Args` struct and one
//! `run(&Args, &Ctx)` function. To add a subcommand: add its module below, one variant to
//! [`Command`] and one arm to [`run`].
//!
//! The contract (issue 2): commands that produce an automaton take `-o OUT` (format by
//! extension) and print a one-line summary; boolean commands print `true`/`false` then the
//! witness; `--json` (global) makes every command print one JSON object instead. Inputs are
//! validated before any output is written.

use std::io::Write as _;
use std::path::Path;

use clap::{Parser, Subcommand};
use serde_json::Value;

use des::{Automaton, Component, Kind, Module};

use crate::files;
use crate::report::{self, BooleanReport};

pub mod bisim;
pub mod check;
pub mod controllable;
pub mod convert;
pub mod decompose;
pub mod determinize;
pub mod equal;
pub mod info;
pub mod minimize;
pub mod nonblocking;
pub mod product;
pub mod project;
pub mod supcon;
pub mod sync;
pub mod trim;

/// `des`: the automata toolbox on `.gen` (libFAUDES), `.json`, `.fsm` (DESUMA), `.wmod`
/// (Supremica) and `.cif` (CIF) files.
#[derive(Debug, Parser)]
#[command(name = "des", version, about, long_about = None)]
pub struct Cli {
    /// Print one JSON object instead of text.
    #[arg(long, global = true)]
    pub json: bool,
    /// Write automata with numbered states (1, 2, ...), as libFAUDES writes them with state
    /// names off: smaller files, faster to write and read.
    #[arg(long, global = true)]
    pub anonymous: bool,
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// Every subcommand of `des`.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the numbers of states, events, transitions, initial and marked states, and whether the automaton is deterministic.
    Info(info::Args),
    /// Parallel composition A || B || ... (shared events synchronize).
    Sync(sync::Args),
    /// Product (meet) of two automata: only common events, synchronized.
    Product(product::Args),
    /// Keep the accessible and coaccessible states.
    Trim(trim::Args),
    /// The minimal deterministic automaton with the same marked and generated languages.
    Minimize(minimize::Args),
    /// Subset construction: a deterministic automaton with the same languages.
    Determinize(determinize::Args),
    /// Natural projection onto some events (the observer by default, the paper's quotient with --quotient).
    Project(project::Args),
    /// The supremal controllable nonblocking sublanguage of SPEC with respect to PLANT.
    Supcon(supcon::Args),
    /// Whether SPEC is controllable with respect to PLANT (controllable events are the plant's).
    Controllable(controllable::Args),
    /// Whether every reachable state can reach a marked state.
    Nonblocking(nonblocking::Args),
    /// Whether A and B have the same marked and generated languages.
    Equal(equal::Args),
    /// Whether A and B are strongly bisimilar.
    Bisim(bisim::Args),
    /// Convert between formats (.gen, .json, .fsm, .wmod, .cif; .dot for output), a module whole or to DIR/.
    Convert(convert::Args),
    /// Whether A is decomposable into its agents' projections (DC1-DC4 with witnesses, and the direct test).
    Decompose(decompose::Args),
    /// Explore the composition A || B || ... on the fly: states, transitions, deadlock and nonblocking with shortest witnesses.
    Check(check::Args),
}

/// Runs a parsed command line.
pub fn run(cli: &Cli) -> anyhow::Result<()> {
    let ctx = Ctx {
        json: cli.json,
        anonymous: cli.anonymous,
    };
    match &cli.command {
        Command::Info(a) => info::run(a, &ctx),
        Command::Sync(a) => sync::run(a, &ctx),
        Command::Product(a) => product::run(a, &ctx),
        Command::Trim(a) => trim::run(a, &ctx),
        Command::Minimize(a) => minimize::run(a, &ctx),
        Command::Determinize(a) => determinize::run(a, &ctx),
        Command::Project(a) => project::run(a, &ctx),
        Command::Supcon(a) => supcon::run(a, &ctx),
        Command::Controllable(a) => controllable::run(a, &ctx),
        Command::Nonblocking(a) => nonblocking::run(a, &ctx),
        Command::Equal(a) => equal::run(a, &ctx),
        Command::Bisim(a) => bisim::run(a, &ctx),
        Command::Convert(a) => convert::run(a, &ctx),
        Command::Decompose(a) => decompose::run(a, &ctx),
        Command::Check(a) => check::run(a, &ctx),
    }
}

/// What every command needs besides its arguments: the output mode.
#[derive(Clone, Copy, Debug)]
pub struct Ctx {
    /// Print one JSON object instead of text.
    pub json: bool,
    /// Write automata without state names (`--anonymous`).
    pub anonymous: bool,
}

impl Ctx {
    /// Prints text to standard output (a closed pipe is an error, not a panic).
    pub fn print(&self, text: &str) -> anyhow::Result<()> {
        let mut out = std::io::stdout().lock();
        out.write_all(text.as_bytes())?;
        out.flush()?;
        Ok(())
    }

    /// Prints one JSON object on one line.
    pub fn print_json(&self, value: &Value) -> anyhow::Result<()> {
        self.print(&format!("{value}\n"))
    }

    /// Prints `text` or `value`, whichever the mode asks for.
    pub fn emit(&self, text: &str, value: &Value) -> anyhow::Result<()> {
        if self.json {
            self.print_json(value)
        } else {
            self.print(text)
        }
    }

    /// `a` as the writing commands write it: without state names under `--anonymous`.
    pub fn written<'a>(&self, a: &'a Automaton) -> std::borrow::Cow<'a, Automaton> {
        if self.anonymous {
            std::borrow::Cow::Owned(a.anonymous())
        } else {
            std::borrow::Cow::Borrowed(a)
        }
    }

    /// `m` as the writing commands write it: its components without state names under
    /// `--anonymous`.
    pub fn written_module(&self, m: &Module) -> Module {
        if !self.anonymous {
            return m.clone();
        }
        let components = m
            .components()
            .iter()
            .map(|c| Component {
                kind: c.kind,
                automaton: c.automaton.anonymous(),
            })
            .collect();
        Module::new(m.name(), components).expect("renaming states keeps a module consistent")
    }

    /// Writes `a` to `out` (as a plant component in `.wmod` and `.cif`), without state names
    /// under `--anonymous`.
    pub fn save(&self, a: &Automaton, out: &Path) -> anyhow::Result<()> {
        self.save_as(a, Kind::Plant, out)
    }

    /// [`Ctx::save`], writing `a` as a component of this kind to `.wmod` and `.cif`.
    pub fn save_as(&self, a: &Automaton, kind: Kind, out: &Path) -> anyhow::Result<()> {
        files::save_as(&self.written(a), kind, out)?;
        Ok(())
    }

    /// Writes `a` to `out` (see [`Ctx::save`]) and reports it: `wrote OUT: N states, M events, K transitions`, or
    /// the counts as JSON with `"output"`. `extra` fields are added to the JSON and printed as
    /// `key: value` lines.
    pub fn save_and_report(
        &self,
        a: &Automaton,
        out: &Path,
        extra: &[(&str, Value)],
    ) -> anyhow::Result<()> {
        self.save_and_report_as(a, Kind::Plant, out, extra)
    }

    /// [`Self::save_and_report`], writing `a` as a component of this kind to `.wmod` and
    /// `.cif`.
    pub fn save_and_report_as(
        &self,
        a: &Automaton,
        kind: Kind,
        out: &Path,
        extra: &[(&str, Value)],
    ) -> anyhow::Result<()> {
        self.save_as(a, kind, out)?;
        let mut v = report::counts_json(a);
        let obj = v.as_object_mut().expect("counts_json makes an object");
        obj.insert("output".into(), Value::from(out.display().to_string()));
        let mut text = format!(
            "wrote {}: {} states, {} events, {} transitions{}\n",
            out.display(),
            a.num_states(),
            a.alphabet().len(),
            a.num_transitions(),
            if a.is_deterministic() {
                ""
            } else {
                " (nondeterministic)"
            }
        );
        for (k, x) in extra {
            obj.insert((*k).into(), x.clone());
            let shown = match x {
                Value::String(s) => s.clone(),
                other => other.to_string(),
            };
            text.push_str(&format!("{k}: {shown}\n"));
        }
        self.emit(&text, &v)
    }

    /// Prints the answer of a boolean command.
    pub fn boolean(&self, r: &BooleanReport) -> anyhow::Result<()> {
        self.emit(&r.to_text(), &r.to_json())
    }
}
