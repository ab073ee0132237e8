//! The `[simulation]` table of a scenario file (DESIGN.md section 7): what the simulator needs
//! beyond the partition, thresholds and formations that `verify` reads (`formation::scenario`).
//!
//! ```toml
//! [simulation]
//! design = "corrected"      # the design to fly (default: corrected if listed, else the first)
//! eta = 0.95                # speed margin of the controller recipe (MATH.md 1.6)
//! exit_share = 0.8          # share of the squared speed budget spent on progress
//! step = 0.05               # RK4 step (s)
//! tolerance = 1e-9          # crossing-time tolerance (s)
//! end_time = 100.0          # end of the flight (s)
//! leader = { start = [0.0, 0.0], velocity = [1.0, 0.0] }
//! # gains = { exit_speed = 0.95, centre_speed = 0.95, hover_gain = 0.27 }  # instead of eta
//! # reference = { reach = [[34.8, 14.3]], alarm = [[], [55.8]] }  # printed beside ours
//! ```
//!
//! The formations' `start_time` fields give the phase switches. The first phase starts from its
//! formation's `initial` offsets; every later one from where the previous phase left the
//! followers, flying them to its `initial` offsets first when the formation gives some
//! ([`crate::flight::Switch`]).

use formation::Point;
use formation::design::DesignName;
use formation::scenario::Scenario;
use serde::{Deserialize, Serialize};

use crate::controller::Gains;
use crate::flight::{FlightParams, Leader, Phase};

/// The leader's straight-line path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeaderSpec {
    /// The position at `t = 0` (m).
    #[serde(default)]
    pub start: [f64; 2],
    /// The constant velocity (m/s).
    #[serde(default = "default_velocity")]
    pub velocity: [f64; 2],
}

fn default_velocity() -> [f64; 2] {
    [1.0, 0.0]
}

impl Default for LeaderSpec {
    fn default() -> Self {
        Self {
            start: [0.0, 0.0],
            velocity: default_velocity(),
        }
    }
}

/// Published numbers to print beside the simulated ones (the paper's hardware-in-the-loop run).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Per phase, each follower's reach time (s after the phase start).
    #[serde(default)]
    pub reach: Vec<Vec<f64>>,
    /// Per phase, the alarm times (s).
    #[serde(default)]
    pub alarm: Vec<Vec<f64>>,
}

/// The `[simulation]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// The design to fly.
    #[serde(default)]
    pub design: Option<DesignName>,
    /// The speed margin `eta` of the controller recipe (used when `gains` is absent).
    #[serde(default = "default_eta")]
    pub eta: f64,
    /// The share of the squared speed budget given to the exit component, the rest centring
    /// (used when `gains` is absent; see [`Gains::with_split`]).
    #[serde(default = "default_share")]
    pub exit_share: f64,
    /// Explicit controller gains.
    #[serde(default)]
    pub gains: Option<Gains>,
    /// The RK4 step (s).
    #[serde(default = "default_step")]
    pub step: f64,
    /// The crossing-time tolerance (s).
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// The end of the flight (s).
    #[serde(default = "default_end")]
    pub end_time: f64,
    /// The leader's path.
    #[serde(default)]
    pub leader: LeaderSpec,
    /// Numbers to print beside ours.
    #[serde(default)]
    pub reference: Option<Reference>,
}

fn default_eta() -> f64 {
    0.95
}
fn default_share() -> f64 {
    0.8
}
fn default_step() -> f64 {
    0.05
}
fn default_tolerance() -> f64 {
    1e-9
}
fn default_end() -> f64 {
    100.0
}

impl Default for SimulationSpec {
    fn default() -> Self {
        Self {
            design: None,
            eta: default_eta(),
            exit_share: default_share(),
            gains: None,
            step: default_step(),
            tolerance: default_tolerance(),
            end_time: default_end(),
            leader: LeaderSpec::default(),
            reference: None,
        }
    }
}

/// Why a `[simulation]` table is not usable.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}{message}", line.map(|l| format!("line {l}: ")).unwrap_or_default())]
pub struct SpecError {
    /// The 1-based line, when known.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

/// The whole file, seen only for its `[simulation]` table.
#[derive(Deserialize)]
struct Outer {
    #[serde(default)]
    simulation: Option<SimulationSpec>,
    #[serde(flatten)]
    _rest: toml::Table,
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())]
        .bytes()
        .filter(|&b| b == b'\n')
        .count()
        + 1
}

impl SimulationSpec {
    /// The paper's scenario (section VI): the defaults, with the paper's reported reach times
    /// (34.8 s, 14.3 s in the first formation) and alarm time (55.8 s) as the reference.
    pub fn paper() -> Self {
        Self {
            reference: Some(Reference {
                reach: vec![vec![34.8, 14.3]],
                alarm: vec![vec![], vec![55.8]],
            }),
            ..Self::default()
        }
    }

    /// The `[simulation]` table of a scenario text, if it has one.
    pub fn parse(text: &str) -> Result<Option<SimulationSpec>, SpecError> {
        let outer: Outer = toml::from_str(text).map_err(|e| SpecError {
            line: e.span().map(|r| line_of(text, r.start)),
            message: e.message().trim().to_string(),
        })?;
        Ok(outer.simulation)
    }

    /// The `[simulation]` table a loaded scenario carries ([`Scenario::simulation`]), if any.
    pub fn from_scenario(scenario: &Scenario) -> Result<Option<SimulationSpec>, SpecError> {
        scenario
            .simulation
            .clone()
            .map(|t| {
                toml::Value::Table(t)
                    .try_into::<SimulationSpec>()
                    .map_err(|e| SpecError {
                        line: None,
                        message: format!("[simulation]: {}", e.message().trim()),
                    })
            })
            .transpose()
    }

    /// The design to fly: the named one, else `corrected` when the scenario lists it, else the
    /// scenario's first design.
    pub fn design_for(&self, scenario: &Scenario) -> Result<DesignName, SpecError> {
        let bad = |message| {
            Err(SpecError {
                line: None,
                message,
            })
        };
        match &self.design {
            Some(d) if scenario.designs.contains(d) => Ok(d.clone()),
            Some(d) => bad(format!(
                "simulation.design = \"{}\" is not one of the scenario's designs",
                d.word()
            )),
            None if scenario.designs.contains(&DesignName::Corrected) => Ok(DesignName::Corrected),
            None => match scenario.designs.first() {
                Some(d) => Ok(d.clone()),
                None => bad("the scenario lists no design".into()),
            },
        }
    }

    /// The controller gains this table gives for `scenario` (what `verify` checks as
    /// obligation 7 with [`crate::vertex::check_all`]).
    pub fn gains(&self, scenario: &Scenario) -> Result<Gains, SpecError> {
        Ok(self.flight_params(scenario)?.gains)
    }

    /// The flight parameters of `scenario` under this table.
    pub fn flight_params(&self, scenario: &Scenario) -> Result<FlightParams, SpecError> {
        let bad = |message| SpecError {
            line: None,
            message,
        };
        let partition = scenario.partition().map_err(|e| bad(e.to_string()))?;
        let u_max = scenario.safety.u_max;
        if !(self.eta > 0.0 && self.eta <= 1.0) {
            return Err(bad(format!(
                "simulation.eta must be in (0, 1], got {}",
                self.eta
            )));
        }
        if !(self.exit_share > 0.0 && self.exit_share < 1.0) {
            return Err(bad(format!(
                "simulation.exit_share must be in (0, 1), got {}",
                self.exit_share
            )));
        }
        let gains = self
            .gains
            .unwrap_or_else(|| Gains::with_split(&partition, u_max, self.eta, self.exit_share));
        let point = |v: &[f64; 2]| Point::new(v[0], v[1]);
        let phases = scenario
            .formations
            .iter()
            .map(|f| Phase {
                start: f.start_time,
                desired: f.offsets.iter().map(point).collect(),
                initial: f.initial.as_ref().map(|v| v.iter().map(point).collect()),
            })
            .collect();
        Ok(FlightParams {
            partition,
            u_max,
            gains,
            d_safe: scenario.safety.d_safe,
            d_alarm: scenario.safety.d_alarm,
            leader: Leader {
                start: point(&self.leader.start),
                velocity: point(&self.leader.velocity),
            },
            phases,
            end_time: self.end_time,
            step: self.step,
            tolerance: self.tolerance,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_is_read_with_defaults() {
        let text = "name = \"x\"\n[simulation]\nstep = 0.1\nleader = { velocity = [2.0, 0.5] }\n";
        let s = SimulationSpec::parse(text).unwrap().unwrap();
        assert_eq!(s.step, 0.1);
        assert_eq!(s.leader.velocity, [2.0, 0.5]);
        assert_eq!(s.leader.start, [0.0, 0.0]);
        assert_eq!((s.eta, s.exit_share), (0.95, 0.8));
        assert_eq!(SimulationSpec::parse("name = \"x\"\n").unwrap(), None);
    }

    #[test]
    fn unknown_simulation_fields_are_named_with_their_line() {
        let text = "name = \"x\"\n[simulation]\nstep = 0.1\nbogus = 3\n";
        let e = SimulationSpec::parse(text).unwrap_err();
        assert!(e.message.contains("bogus"), "{e}");
        assert!(e.line.is_some(), "{e}");
    }

    #[test]
    fn the_default_gains_pass_the_vertex_check() {
        let scenario = Scenario::paper();
        let spec = SimulationSpec::paper();
        let gains = spec.gains(&scenario).unwrap();
        assert!((gains.exit_speed - 1.425 * 0.8f64.sqrt()).abs() < 1e-12);
        let p = scenario.partition().unwrap();
        assert!(
            crate::vertex::check_all(&p, scenario.safety.u_max, &gains)
                .verdict
                .holds()
        );
        let bad = SimulationSpec {
            exit_share: 1.0,
            ..SimulationSpec::paper()
        };
        assert!(
            bad.gains(&scenario)
                .unwrap_err()
                .message
                .contains("exit_share")
        );
    }

    #[test]
    fn a_scenario_with_a_simulation_table_loads_for_both_readers() {
        let text = format!(
            "{}\n[simulation]\nstep = 0.1\neta = 0.9\n",
            formation::scenario::PAPER_TOML
        );
        let scenario = Scenario::parse(&text).unwrap();
        let from_file = SimulationSpec::parse(&text).unwrap().unwrap();
        let carried = SimulationSpec::from_scenario(&scenario).unwrap().unwrap();
        assert_eq!(from_file, carried);
        assert_eq!((carried.step, carried.eta), (0.1, 0.9));
        assert_eq!(
            SimulationSpec::from_scenario(&Scenario::paper()).unwrap(),
            None
        );
        let bad = Scenario::parse(&format!(
            "{}\n[simulation]\nbogus = 1\n",
            formation::scenario::PAPER_TOML
        ))
        .unwrap();
        assert!(
            SimulationSpec::from_scenario(&bad)
                .unwrap_err()
                .message
                .contains("bogus")
        );
    }
}
