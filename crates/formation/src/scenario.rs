//! Scenario files (TOML): the partition, the thresholds, the formations to verify, the designs
//! and the verdict expected for every proof obligation (DESIGN.md sections 4, 5 and 7).
//!
//! [`Scenario::parse`] validates everything on load and reports the first problem with its line
//! when the TOML parser knows it. [`Scenario::paper`] is the built-in paper scenario, the text of
//! `models/paper.toml` compiled in.
//!
//! ```toml
//! name = "paper"
//! designs = ["paper", "corrected"]
//! [partition]
//! r_max = 50.0
//! n_r = 11
//! n_theta = 33
//! [safety]
//! d_safe = 3.0
//! d_alarm = 15.0
//! u_max = 1.5
//! [[formation]]
//! name = "phase1"
//! offsets = [[12.0, 10.0], [-12.0, -10.0]]
//! initial = [[-41.9, -0.9], [-17.5, 0.5]]
//! [expect.paper]
//! collision-free = "violated"
//! ```
//!
//! A design from automaton files (issue 17) is named in `designs` and described by a table
//! `[design.NAME]` with `pair_supervisor = "FILE"` and optionally `follower_module = "FILE"`,
//! paths relative to the scenario file ([`DesignFiles`]). The library does no IO: the binaries
//! read the files and hand the design over with [`Scenario::attach`].

use std::collections::BTreeMap;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::design::paper::Paper;
use crate::design::{Design, DesignName, corrected, paper, synthesized};
use crate::error::FormationError;
use crate::geometry::Geometry;
use crate::obligation::Obligation;
use crate::partition::{Partition, Point, Region};

/// The most followers a scenario may have: event names number a pair of followers by its two
/// one-digit indices (`Ca_12F`, `Clr_21`), which ten followers would make ambiguous. Whether
/// the closed loop of that many followers fits the engine's packed state and component limit
/// is the engine's to say, with its own error, when it is built.
pub const MAX_FOLLOWERS: usize = 9;

/// The text of the built-in paper scenario (`models/paper.toml`).
pub const PAPER_TOML: &str = include_str!("../../../models/paper.toml");

/// A verdict word as written in a scenario's expectations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Expected {
    /// The obligation must hold.
    Holds,
    /// The obligation must be violated (a counterexample is expected).
    Violated,
    /// The obligation cannot be decided by this build (say why in the model file's comments).
    Unknown,
}

impl Expected {
    /// The word: `holds`, `violated` or `unknown`.
    pub fn word(self) -> &'static str {
        match self {
            Expected::Holds => "holds",
            Expected::Violated => "violated",
            Expected::Unknown => "unknown",
        }
    }
}

/// One expectation: a verdict for every formation, or one per formation name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Expectation {
    /// The same verdict for every formation.
    All(Expected),
    /// A verdict per formation name.
    PerFormation(BTreeMap<String, Expected>),
}

/// The partition section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartitionSpec {
    /// `R_m` (metres).
    pub r_max: f64,
    /// `n_r`.
    pub n_r: usize,
    /// `n_theta`.
    pub n_theta: usize,
}

/// The safety section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Safety {
    /// Region pairs closer than this are collision pairs (metres).
    pub d_safe: f64,
    /// Region pairs closer than this are alarm pairs (metres).
    pub d_alarm: f64,
    /// The velocity bound `|u| <= u_max` of the region controllers (m/s, section 7).
    pub u_max: f64,
}

/// One formation (a phase of the flight): desired offsets in the leader frame and the initial
/// offsets from them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Formation {
    /// The formation's name (used in reports and expectations).
    pub name: String,
    /// Each follower's desired offset from the leader `Delta_d_k`.
    pub offsets: Vec<[f64; 2]>,
    /// Each follower's initial offset from its desired position `Delta_0_k`. Required for the
    /// first formation; a later one without it starts where the previous formation left the
    /// followers (the simulator's continuous switch; the proofs cover every initial pair).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<Vec<[f64; 2]>>,
    /// The time the formation starts in the simulation (seconds; informative here).
    #[serde(default)]
    pub start_time: f64,
}

/// A `[design.NAME]` table: the files of a design from automaton files (paths relative to the
/// scenario file; any format the automata layer reads).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignFiles {
    /// The pair supervisor, over `{k}` and `{l}` (`design::file`).
    pub pair_supervisor: String,
    /// The follower module replacing `K_Fk`, over `{k}` and `{o}`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub follower_module: Option<String>,
}

/// The designs from files a binary has read and attached ([`Scenario::attach`]).
#[derive(Clone, Debug, Default)]
struct Attached(BTreeMap<String, Arc<Paper>>);

impl PartialEq for Attached {
    /// Two scenarios are equal by their text: what is attached is read from the files it names.
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// A scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The scenario's name.
    pub name: String,
    /// A sentence about it.
    #[serde(default)]
    pub description: String,
    /// The designs to verify, in order.
    pub designs: Vec<DesignName>,
    /// The partition.
    pub partition: PartitionSpec,
    /// The thresholds.
    pub safety: Safety,
    /// The formations (phases) to verify.
    #[serde(rename = "formation")]
    pub formations: Vec<Formation>,
    /// Per design, per obligation, the expected verdict (an unknown obligation name is a
    /// parse error, with its line).
    #[serde(default)]
    pub expect: BTreeMap<DesignName, BTreeMap<Obligation, Expectation>>,
    /// The `[simulation]` table, read by the simulator (crate `sim`, `simulate`); `verify`
    /// only takes the controller gains from it for obligation 7.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulation: Option<toml::Table>,
    /// The designs from automaton files, by name (`[design.NAME]` tables).
    #[serde(default, rename = "design", skip_serializing_if = "BTreeMap::is_empty")]
    pub files: BTreeMap<String, DesignFiles>,
    #[serde(skip)]
    attached: Attached,
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())]
        .bytes()
        .filter(|&b| b == b'\n')
        .count()
        + 1
}

impl Scenario {
    /// The built-in paper scenario.
    pub fn paper() -> Self {
        Self::parse(PAPER_TOML).expect("models/paper.toml is valid (tested)")
    }

    /// Parses and validates a scenario.
    pub fn parse(text: &str) -> Result<Self, FormationError> {
        let s: Scenario = toml::from_str(text).map_err(|e| FormationError::Parse {
            line: e.span().map(|r| line_of(text, r.start)),
            message: e.message().trim().to_string(),
        })?;
        s.validate_designs(text)?;
        s.validate()?;
        Ok(s)
    }

    /// Every design named in `designs` is built in or has its `[design.NAME]` table, and no
    /// table takes a built-in design's name (parse errors with the line of the name).
    fn validate_designs(&self, text: &str) -> Result<(), FormationError> {
        let line = |word: &str, table: bool| {
            let quoted = format!("\"{word}\"");
            let header = format!("[design.{word}]");
            text.lines()
                .position(|l| {
                    let l = l.split('#').next().unwrap_or_default();
                    if table {
                        l.trim() == header
                    } else {
                        l.contains(&quoted)
                    }
                })
                .map(|i| i + 1)
        };
        for name in self.files.keys() {
            if DesignName::from_word(name).builtin().is_some() {
                return Err(FormationError::Parse {
                    line: line(name, true),
                    message: format!(
                        "[design.{name}]: '{name}' is a built-in design; a design from files \
                         needs a name of its own"
                    ),
                });
            }
        }
        for d in &self.designs {
            if let DesignName::File(name) = d {
                if !self.files.contains_key(&**name) {
                    return Err(FormationError::Parse {
                        line: line(name, false),
                        message: format!(
                            "unknown design '{name}' (known: paper, corrected, synthesized, \
                             or a design from files described by a [design.{name}] table)"
                        ),
                    });
                }
            }
        }
        for d in self.expect.keys() {
            if let DesignName::File(name) = d {
                if !self.files.contains_key(&**name) && !self.designs.contains(d) {
                    return Err(FormationError::Parse {
                        line: text
                            .lines()
                            .position(|l| l.trim() == format!("[expect.{name}]"))
                            .map(|i| i + 1),
                        message: format!("expect.{name} names an unknown design '{name}'"),
                    });
                }
            }
        }
        Ok(())
    }

    /// Attaches the design from files `name` (its `[design.NAME]` table), read by a binary.
    pub fn attach(&mut self, name: &str, design: Paper) -> Result<(), FormationError> {
        if !self.files.contains_key(name) {
            return Err(FormationError::Parameter(format!(
                "the scenario has no [design.{name}] table"
            )));
        }
        self.attached.0.insert(name.to_string(), Arc::new(design));
        Ok(())
    }

    /// The design from files `name`, when it has been attached.
    pub fn attached(&self, name: &str) -> Option<&crate::design::file::FileDesign> {
        self.attached.0.get(name).and_then(|d| d.files())
    }

    /// The designs of `designs` that come from files, with their tables.
    pub fn file_designs(&self) -> impl Iterator<Item = (&str, &DesignFiles)> {
        self.designs.iter().filter_map(|d| match d {
            DesignName::File(name) => self
                .files
                .get_key_value(&**name)
                .map(|(k, v)| (k.as_str(), v)),
            _ => None,
        })
    }

    /// The design `name`: a built-in one, or a design from files that has been attached.
    pub fn design(&self, name: &DesignName) -> Result<Arc<dyn Design>, FormationError> {
        Ok(match name {
            DesignName::Paper => Arc::new(paper::PAPER.clone()),
            DesignName::Corrected => Arc::new(corrected::Corrected),
            DesignName::Synthesized => Arc::new(synthesized::Synthesized),
            DesignName::File(n) => match self.attached.0.get(&**n) {
                Some(d) => d.clone(),
                None => {
                    return Err(FormationError::Parameter(format!(
                        "the design '{n}' from files has not been read (its [design.{n}] \
                         table names the files; the binaries read them)"
                    )));
                }
            },
        })
    }

    /// The number of followers.
    pub fn followers(&self) -> usize {
        self.formations.first().map_or(0, |f| f.offsets.len())
    }

    /// The partition.
    pub fn partition(&self) -> Result<Partition, FormationError> {
        Partition::new(
            self.partition.r_max,
            self.partition.n_r,
            self.partition.n_theta,
        )
    }

    /// The geometry of formation `f`.
    ///
    /// Its distance tables take a few tenths of a second at the paper's resolution, and
    /// validation, warnings and the obligations all ask for them: the last few geometries
    /// built are kept, keyed by every number they are computed from, and cloned.
    pub fn geometry(&self, f: &Formation) -> Result<Geometry, FormationError> {
        type Key = (Vec<u64>, usize, usize);
        static RECENT: std::sync::Mutex<Vec<(Key, Geometry)>> = std::sync::Mutex::new(Vec::new());
        const KEEP: usize = 8;
        let mut numbers = vec![
            self.partition.r_max.to_bits(),
            self.safety.d_safe.to_bits(),
            self.safety.d_alarm.to_bits(),
        ];
        numbers.extend(
            f.offsets
                .iter()
                .flat_map(|o| [o[0].to_bits(), o[1].to_bits()]),
        );
        let key = (numbers, self.partition.n_r, self.partition.n_theta);
        let partition = self.partition()?;
        let recent = || {
            RECENT
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
        };
        if let Some((_, g)) = recent().iter().find(|(k, _)| *k == key) {
            return Ok(g.clone());
        }
        let g = Geometry::new(
            partition,
            f.offsets.iter().map(|o| Point::new(o[0], o[1])).collect(),
            self.safety.d_safe,
            self.safety.d_alarm,
        );
        let mut r = recent();
        if r.len() == KEEP {
            r.remove(0);
        }
        r.push((key, g.clone()));
        Ok(g)
    }

    /// The initial regions of formation `f` (validated to exist), `None` when the formation
    /// states no initial offsets.
    pub fn initial_regions(&self, f: &Formation) -> Result<Option<Vec<Region>>, FormationError> {
        let p = self.partition()?;
        let Some(initial) = &f.initial else {
            return Ok(None);
        };
        initial
            .iter()
            .enumerate()
            .map(|(k, d)| {
                p.locate(Point::new(d[0], d[1])).ok_or_else(|| {
                    FormationError::Parameter(format!(
                        "formation '{}': the initial offset ({}, {}) of follower {} lies outside \
                         the control horizon R_m = {}",
                        f.name,
                        d[0],
                        d[1],
                        k + 1,
                        p.r_max()
                    ))
                })
            })
            .collect::<Result<_, _>>()
            .map(Some)
    }

    /// Remarks about the scenario that are not errors: initial positions whose regions are
    /// already a collision pair on this partition (the proofs quantify over every other pair).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        for f in &self.formations {
            let (Ok(g), Ok(Some(init))) = (self.geometry(f), self.initial_regions(f)) else {
                continue;
            };
            for k in 0..init.len() {
                for l in k + 1..init.len() {
                    if g.is_collision(k, init[k], l, init[l]) {
                        out.push(format!(
                            "formation '{}': the initial regions {} and {} of followers {} and {} \
                             are already a collision pair on this partition ({:.2} m < d_safe)",
                            f.name,
                            init[k],
                            init[l],
                            k + 1,
                            l + 1,
                            g.dmin(k, init[k], l, init[l])
                        ));
                    }
                }
            }
        }
        out
    }

    /// The expectation for `obligation` of `design` in formation `formation`, if the file says.
    pub fn expected(
        &self,
        design: &DesignName,
        obligation: Obligation,
        formation: &str,
    ) -> Option<Expected> {
        match self.expect.get(design)?.get(&obligation)? {
            Expectation::All(e) => Some(*e),
            Expectation::PerFormation(m) => m.get(formation).copied(),
        }
    }

    fn validate(&self) -> Result<(), FormationError> {
        let bad = |m: String| Err(FormationError::Parameter(m));
        let p = self.partition()?;
        let s = &self.safety;
        for (name, v) in [
            ("d_safe", s.d_safe),
            ("d_alarm", s.d_alarm),
            ("u_max", s.u_max),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("safety.{name} must be a positive number, got {v}"));
            }
        }
        if s.d_alarm <= s.d_safe {
            return bad(format!(
                "safety.d_alarm ({}) must exceed safety.d_safe ({})",
                s.d_alarm, s.d_safe
            ));
        }
        let diam = p.max_diameter();
        if s.d_alarm - s.d_safe <= diam {
            return bad(format!(
                "d_alarm - d_safe = {:.3} m must exceed the largest region diameter {:.3} m \
                 (R_m = {}, n_r = {}, n_theta = {}): one crossing could skip the alarm zone",
                s.d_alarm - s.d_safe,
                diam,
                p.r_max(),
                p.n_r(),
                p.n_theta()
            ));
        }
        if self.designs.is_empty() {
            return bad("designs must name at least one design".into());
        }
        if self.formations.is_empty() {
            return bad("at least one [[formation]] is needed".into());
        }
        if self.formations[0].initial.is_none() {
            return bad(format!(
                "formation '{}': the first formation needs initial offsets",
                self.formations[0].name
            ));
        }
        let n = self.followers();
        if !(2..=MAX_FOLLOWERS).contains(&n) {
            return bad(format!(
                "formation '{}': {} followers; 2 to {MAX_FOLLOWERS} are supported (events name \
                 a pair of followers by two digits)",
                self.formations[0].name, n
            ));
        }
        let mut names = std::collections::HashSet::new();
        for f in &self.formations {
            if !names.insert(f.name.as_str()) {
                return bad(format!("two formations are called '{}'", f.name));
            }
            let initial = f.initial.as_deref().unwrap_or_default();
            if f.offsets.len() != n || (f.initial.is_some() && initial.len() != n) {
                return bad(format!(
                    "formation '{}': every formation needs {} offsets and, when it states them, \
                     {} initial offsets",
                    f.name, n, n
                ));
            }
            if f.offsets
                .iter()
                .chain(initial)
                .flatten()
                .any(|v| !v.is_finite())
            {
                return bad(format!(
                    "formation '{}': a coordinate is not finite",
                    f.name
                ));
            }
            let g = self.geometry(f)?;
            self.initial_regions(f)?;
            let ring1: Vec<Region> = p.regions().filter(|r| r.is_first_circle()).collect();
            for k in 0..n {
                for l in k + 1..n {
                    let gap = ring1
                        .iter()
                        .flat_map(|&a| ring1.iter().map(move |&b| (a, b)))
                        .map(|(a, b)| g.dmin(k, a, l, b))
                        .fold(f64::INFINITY, f64::min);
                    if gap < s.d_safe {
                        return bad(format!(
                            "formation '{}': the desired positions of followers {} and {} are in \
                             collision (their first-circle regions come within {:.3} m < d_safe)",
                            f.name,
                            k + 1,
                            l + 1,
                            gap
                        ));
                    }
                    if gap < s.d_alarm {
                        return bad(format!(
                            "formation '{}': the first-circle regions of followers {} and {} come \
                             within {:.3} m < d_alarm = {}: the formation itself would raise alarms",
                            f.name,
                            k + 1,
                            l + 1,
                            gap,
                            s.d_alarm
                        ));
                    }
                }
            }
        }
        for (design, table) in &self.expect {
            if !self.designs.contains(design) {
                return bad(format!(
                    "expect.{} names a design that is not in designs",
                    design.word()
                ));
            }
            for (obligation, e) in table {
                if let Expectation::PerFormation(m) = e {
                    for f in m.keys() {
                        if !names.contains(f.as_str()) {
                            return bad(format!(
                                "expect.{}.{}: unknown formation '{}'",
                                design.word(),
                                obligation,
                                f
                            ));
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper scenario with `find` replaced in the first line (not a comment) containing it.
    fn with(find: &str, replace: &str) -> Result<Scenario, FormationError> {
        let mut done = false;
        let text: Vec<String> = PAPER_TOML
            .lines()
            .map(|l| {
                if !done && !l.starts_with('#') && l.contains(find) {
                    done = true;
                    l.replacen(find, replace, 1)
                } else {
                    l.to_string()
                }
            })
            .collect();
        assert!(done, "{find}");
        Scenario::parse(&text.join("\n"))
    }

    fn message(r: Result<Scenario, FormationError>) -> String {
        match r {
            Ok(s) => panic!("accepted: {:?} {:?}", s.partition, s.safety),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn the_paper_scenario_loads() {
        let s = Scenario::paper();
        assert_eq!(s.followers(), 2);
        assert_eq!(s.formations.len(), 2);
        let f = &s.formations[0];
        assert_eq!(
            s.initial_regions(f).unwrap(),
            Some(vec![Region::new(9, 17), Region::new(4, 16)])
        );
        // The second formation starts where the first left the followers.
        assert_eq!(s.initial_regions(&s.formations[1]).unwrap(), None);
    }

    /// A scenario of `offsets.len()` followers on a coarse partition (8 regions per follower),
    /// each starting 5 m from its desired position.
    fn team(offsets: &[[f64; 2]]) -> Result<Scenario, FormationError> {
        let list =
            |f: &dyn Fn(&[f64; 2]) -> String| offsets.iter().map(f).collect::<Vec<_>>().join(", ");
        Scenario::parse(&format!(
            "name = \"team\"\ndesigns = [\"corrected\"]\n\
             [partition]\nr_max = 20.0\nn_r = 3\nn_theta = 5\n\
             [safety]\nd_safe = 1.0\nd_alarm = 30.0\nu_max = 1.5\n\
             [[formation]]\nname = \"f\"\noffsets = [{}]\ninitial = [{}]\n",
            list(&|o| format!("[{:.1}, {:.1}]", o[0], o[1])),
            list(&|_| "[5.0, 0.0]".to_string()),
        ))
    }

    /// 2 to [`MAX_FOLLOWERS`] followers load; one, or ten (whose pair names would be
    /// ambiguous), are rejected with the count named.
    #[test]
    fn a_scenario_takes_two_to_nine_followers() {
        let ring = |n: usize, r: f64| -> Vec<[f64; 2]> {
            (0..n)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / n as f64;
                    [r * a.cos(), r * a.sin()]
                })
                .collect()
        };
        let five = team(&ring(5, 45.0)).expect("five followers load");
        assert_eq!(five.followers(), 5);
        for n in [1, 10] {
            let m = message(team(&ring(n, 45.0)));
            assert!(
                m.contains(&format!(
                    "formation 'f': {n} followers; 2 to 9 are supported"
                )),
                "{m}"
            );
        }
    }

    #[test]
    fn bad_inputs_are_named() {
        assert!(message(with("n_r = 11", "n_r = 1")).contains("n_r must be at least 2"));
        assert!(message(with("d_alarm = 15.0", "d_alarm = 12.0")).contains("largest region"));
        assert!(message(with("d_alarm = 15.0", "d_alarm = 2.0")).contains("must exceed"));
        assert!(
            message(with(
                "[12.0, 10.0], [-12.0, -10.0]",
                "[12.0, 10.0], [12.5, 10.0]"
            ))
            .contains("in collision")
        );
        assert!(
            message(with(
                "[12.0, 10.0], [-12.0, -10.0]",
                "[12.0, 10.0], [-6.0, -5.0]"
            ))
            .contains("raise alarms")
        );
        assert!(message(with("[-41.9, -0.9]", "[-60.0, 0.0]")).contains("outside"));
        assert!(
            message(with("initial = [[-41.9, -0.9], [-17.5, 0.5]]", ""))
                .contains("formation 'phase1': the first formation needs initial offsets")
        );
        let e = with("n_theta = 33", "n_theta = \"x\"").unwrap_err();
        assert!(
            matches!(e, FormationError::Parse { line: Some(_), .. }),
            "{e}"
        );
        assert!(message(with("[safety]", "[safety]\nbogus = 1")).contains("bogus"));
    }

    #[test]
    fn an_unknown_obligation_in_expect_is_rejected_with_its_line() {
        let text = PAPER_TOML.replacen(
            "[expect.paper]\n",
            "[expect.paper]\nbogus-row = \"holds\"\n",
            1,
        );
        assert_ne!(
            text, PAPER_TOML,
            "the paper scenario has an [expect.paper] table"
        );
        let line = text
            .lines()
            .position(|l| l.starts_with("bogus-row"))
            .expect("inserted")
            + 1;
        let e = Scenario::parse(&text).unwrap_err();
        let FormationError::Parse {
            line: Some(at),
            message,
        } = &e
        else {
            panic!("not a parse error with a line: {e}");
        };
        assert_eq!(*at, line, "{e}");
        assert!(
            message.contains("unknown obligation 'bogus-row' (known: kf-controllable,"),
            "{e}"
        );
    }
}
