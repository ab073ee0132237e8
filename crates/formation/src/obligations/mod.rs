//! The proof obligations of DESIGN.md section 5, run on a scenario for each design, as a
//! [`Report`]: rows of verdicts with counts and counterexamples in the paper's vocabulary.
//!
//! The obligations, their numbers and what each checks: [`crate::obligation`]. The rows every
//! design shares are run here (obligations 1 and 7 in `obligations/shared.rs`, the closed-loop
//! rows of obligation 6 in `obligations/closed_loop.rs`); each design runs its own
//! ([`crate::design::Design::rows`]).
//!
//! The library does no IO: progress goes to a callback, the report is a value.

mod closed_loop;
mod shared;

use des::Verdict;
use serde::Serialize;

use crate::design::{DesignName, Finding, Input};
use crate::error::FormationError;
use crate::models::Names;
use crate::obligation::Obligation;
use crate::scenario::{Expected, Scenario};
use crate::witness::{Conditions, Witness, serialize_verdict};

pub use closed_loop::{check_closed_loop, closed_loop_counterexamples, closed_loop_witness};
pub(crate) use closed_loop::{check_model, property, witnessed};

/// One row of the table. `verify --json` and the proof files are this type serialized (and
/// [`Report`]), so a new field shows in both.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// DESIGN.md section 5 number.
    pub number: u8,
    /// The obligation (serialized by name).
    pub obligation: Obligation,
    /// The design.
    pub design: DesignName,
    /// The formation, for obligations that depend on the geometry (`null` otherwise).
    pub formation: Option<String>,
    /// The verdict with its witness or reason (a violation's reason is its summary).
    #[serde(serialize_with = "serialize_verdict")]
    pub verdict: Verdict<Witness>,
    /// States explored (the checked product's size).
    pub states: u64,
    /// Transitions explored.
    pub transitions: u64,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// What the scenario expects, if it says.
    pub expected: Option<Expected>,
    /// Whether the verdict meets the expectation (`true` when there is none).
    pub meets_expectation: bool,
    /// What exactly was checked.
    pub note: String,
    /// The conditions the row's verdict rests on, each decided on its own (the paper design's
    /// `decomposable` row: DC1-DC4 and the direct test); the expectation applies to the row.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub conditions: Option<Conditions>,
}

/// Whether `verdict` meets the expectation (`true` when there is none).
fn meets(expected: Option<Expected>, verdict: &Verdict<Witness>) -> bool {
    expected.is_none_or(|e| e.word() == verdict.word())
}

/// The progress callback of a run: what is being explored, states found so far.
pub type ProgressFn<'a> = &'a (dyn Fn(&str, u64) + Sync);

/// The vertex-condition check of obligation 7: the verdict and the number of conditions.
pub type VertexFn<'a> = &'a dyn Fn(&Scenario) -> (Verdict<Witness>, u64);

/// Options of a run.
#[derive(Default)]
pub struct Options<'a> {
    /// Worker threads for the closed-loop explorations (0: one per core).
    pub threads: usize,
    /// State budget of every exploration (verdict unknown beyond it).
    pub max_states: Option<u64>,
    /// Only these obligations (all when empty).
    pub only: Vec<Obligation>,
    /// Progress of long explorations: (what, states so far).
    pub progress: Option<ProgressFn<'a>>,
    /// The vertex-condition check of obligation 7, when the simulator provides one: it gets the
    /// scenario and returns the verdict with a count of conditions checked.
    pub vertex_conditions: Option<VertexFn<'a>>,
}

/// The whole report of a scenario.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The scenario's name.
    pub scenario: String,
    /// Partition and thresholds, for the reader.
    pub parameters: String,
    /// Whether every row meets its expectation.
    pub result: bool,
    /// Remarks about the scenario (see [`Scenario::warnings`]).
    pub warnings: Vec<String>,
    /// Every row, in table order.
    pub rows: Vec<Row>,
}

/// A run in progress: the scenario, what the designs' rows are decided on, and the rows so far.
struct Ctx<'a, 'b> {
    scenario: &'a Scenario,
    options: &'a Options<'b>,
    input: Input<'a>,
    rows: Vec<Row>,
    /// The rows of obligations 1 and 7, which do not depend on the collision-avoidance
    /// design: computed for the first design, copied for the others ([`Ctx::reuse_shared`]).
    shared: Vec<Row>,
}

impl Ctx<'_, '_> {
    fn wanted(&self, obligation: Obligation) -> bool {
        self.input.wanted(obligation)
    }

    /// Copies the row of `obligation` computed for an earlier design, if there is one, for
    /// `design`.
    fn reuse_shared(&mut self, obligation: Obligation, design: &DesignName) -> bool {
        let Some(row) = self.shared.iter().find(|r| r.obligation == obligation) else {
            return false;
        };
        let mut row = row.clone();
        row.design = design.clone();
        row.expected = self.scenario.expected(design, obligation, "");
        row.meets_expectation = meets(row.expected, &row.verdict);
        row.note = format!("{} (shared by every design)", row.note);
        self.rows.push(row);
        true
    }

    /// Keeps the row just pushed for the other designs (see [`Ctx::reuse_shared`]).
    fn share_last(&mut self) {
        self.shared.extend(self.rows.last().cloned());
    }

    /// Adds `finding` as a row of `design`, with the scenario's expectation.
    fn push(&mut self, design: &DesignName, finding: Finding) {
        let expected = self.scenario.expected(
            design,
            finding.obligation,
            finding.formation.as_deref().unwrap_or(""),
        );
        self.rows.push(Row {
            number: finding.obligation.number(),
            obligation: finding.obligation,
            design: design.clone(),
            formation: finding.formation,
            meets_expectation: meets(expected, &finding.verdict),
            verdict: finding.verdict,
            states: finding.states,
            transitions: finding.transitions,
            seconds: finding.seconds,
            expected,
            note: finding.note,
            conditions: finding.conditions,
        });
    }
}

/// Runs every requested obligation of every design of the scenario.
pub fn run(scenario: &Scenario, options: &Options) -> Result<Report, FormationError> {
    let partition = scenario.partition()?;
    let n = scenario.followers();
    let formations = scenario
        .formations
        .iter()
        .map(|f| Ok((f.name.clone(), scenario.geometry(f)?)))
        .collect::<Result<_, FormationError>>()?;
    let mut cx = Ctx {
        scenario,
        options,
        input: Input {
            partition,
            names: Names::new(n),
            formations,
            threads: options.threads,
            max_states: options.max_states,
            only: &options.only,
        },
        rows: Vec::new(),
        shared: Vec::new(),
    };
    for design in &scenario.designs {
        run_design(&mut cx, design)?;
    }
    let s = &scenario.safety;
    let mut rows = cx.rows;
    rows.sort_by_key(|r| {
        (
            scenario.designs.iter().position(|d| *d == r.design),
            r.obligation,
            r.formation
                .as_ref()
                .and_then(|f| scenario.formations.iter().position(|x| &x.name == f)),
        )
    });
    Ok(Report {
        scenario: scenario.name.clone(),
        parameters: format!(
            "N = {n}, R_m = {}, n_r = {}, n_theta = {} ({} regions per follower), d_safe = {}, \
             d_alarm = {}, u_max = {}",
            partition.r_max(),
            partition.n_r(),
            partition.n_theta(),
            partition.num_regions(),
            s.d_safe,
            s.d_alarm,
            s.u_max
        ),
        result: rows.iter().all(|r| r.meets_expectation),
        warnings: scenario.warnings(),
        rows,
    })
}

/// The rows of one design: obligation 1, the design's own rows, the closed-loop rows of every
/// formation, obligation 7.
fn run_design(cx: &mut Ctx, name: &DesignName) -> Result<(), FormationError> {
    let design = cx.scenario.design(name)?;
    let shared = design.shared_rows();
    if cx.wanted(Obligation::KfControllable) && shared.contains(&Obligation::KfControllable) {
        shared::kf_controllable(cx, name, &*design)?;
    }
    if design.own_rows().iter().any(|&o| cx.wanted(o)) {
        for finding in design.rows(&cx.input)? {
            cx.push(name, finding);
        }
    }
    let aliases = design.decided_on_closed_loop();
    let closed = Obligation::CLOSED_LOOP.iter().any(|o| shared.contains(o));
    if closed
        && (Obligation::CLOSED_LOOP.iter().any(|&o| cx.wanted(o))
            || aliases.iter().any(|a| cx.wanted(a.row)))
    {
        for f in cx.scenario.formations.clone() {
            closed_loop::rows(cx, name, &f)?;
        }
    }
    if cx.wanted(Obligation::VertexConditions) && shared.contains(&Obligation::VertexConditions) {
        shared::vertex_conditions(cx, name);
    }
    Ok(())
}
