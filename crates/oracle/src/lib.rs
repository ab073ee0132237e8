//! # oracle: libFAUDES as the differential-testing oracle
//!
//! Test support for the Aviary crates (DESIGN.md section 8, `LIBFAUDES.md`): runs libFAUDES,
//! through its Python bindings (`pip install faudes`), on the same `.gen` files as our own
//! algorithms, so that tests can compare languages and verdicts. This crate does IO (it writes
//! files and starts Python); it is never a dependency of a library, only of tests.
//!
//! - [`Oracle::locate`] finds the oracle Python: `$AVIARY_FAUDES_PYTHON`, else
//!   `<repo>/.venv/bin/python` when it imports `faudes` (`cargo xtask test` creates that venv).
//! - [`Oracle::for_tests`] is what a test calls: when no oracle is set up it prints
//!   [`SKIP_MESSAGE`] and returns `None` (the test passes), except under
//!   `AVIARY_REQUIRE_ORACLE=1` (set by `cargo xtask test`), where it panics.
//! - A [`Batch`] collects many jobs; [`Oracle::run`] runs them all in *one* Python process
//!   (`tests/oracle/faudes_oracle.py`; starting Python and importing `faudes` is the slow part)
//!   and returns one [`Outcome`] per job.
//! - [`Report`] collects disagreements and fails the test with the case files' paths and
//!   contents.
//! - [`spin`] runs SPIN's breadth-first search on a Promela model and reads the states it
//!   stored (the second oracle, for the checker's and the closed loop's Promela exports).
//!
//! ## Example
//! ```no_run
//! use des::automaton::from_lists;
//! use oracle::{Batch, Op, Oracle};
//! let Some(faudes) = Oracle::for_tests() else { return };
//! let m = from_lists("M", &[("I", "s", "W"), ("W", "f", "I")], &["I"], &["I"], &["s"]);
//! let mut batch = Batch::new("example").unwrap();
//! batch.push(Op::IsNonblocking, &[&m]).unwrap();
//! let outcomes = faudes.run(&mut batch).unwrap();
//! assert_eq!(outcomes[0].result, Some(true));
//! ```

pub mod models;
pub mod spin;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Once, OnceLock};

use des::Automaton;
use serde::Deserialize;
use serde_json::{Value, json};
use thiserror::Error;

/// What a test prints when it skips because libFAUDES is not set up.
pub const SKIP_MESSAGE: &str = "oracle tests skipped: libFAUDES not set up; run `cargo xtask test`";

/// The environment variable naming the oracle Python interpreter.
pub const PYTHON_VAR: &str = "AVIARY_FAUDES_PYTHON";

/// The environment variable that turns a missing oracle into a test failure (`1`).
pub const REQUIRE_VAR: &str = "AVIARY_REQUIRE_ORACLE";

/// What can go wrong when driving the oracle.
#[derive(Debug, Error)]
pub enum OracleError {
    /// No usable oracle Python was found.
    #[error("libFAUDES oracle unavailable: {0}")]
    Unavailable(String),
    /// A file or process operation failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The oracle script exited with an error.
    #[error("oracle script {script} failed ({status}); its error output:\n{stderr}")]
    Script {
        /// The script's path.
        script: String,
        /// The exit status.
        status: String,
        /// What it printed on standard error.
        stderr: String,
    },
    /// An automaton cannot be written as a `.gen` file (an event name libFAUDES cannot read).
    #[error("cannot write automaton '{automaton}' as .gen: {message}")]
    Unwritable {
        /// The automaton's name.
        automaton: String,
        /// Why.
        message: String,
    },
    /// The oracle's answers could not be read.
    #[error("cannot read the oracle's results {path}: {message}")]
    Results {
        /// The file that was read.
        path: String,
        /// What is wrong with it.
        message: String,
    },
}

fn io_err(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> OracleError {
    let context = context.into();
    move |source| OracleError::Io { context, source }
}

/// The repository root (this crate lives in `<root>/crates/oracle`).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("crates/oracle sits two levels below the repository root")
        .to_path_buf()
}

/// The Python side of the oracle, `tests/oracle/faudes_oracle.py`.
pub fn script_path() -> PathBuf {
    repo_root().join("tests/oracle/faudes_oracle.py")
}

/// Whether `AVIARY_REQUIRE_ORACLE=1` is set.
pub fn required() -> bool {
    std::env::var(REQUIRE_VAR).is_ok_and(|v| v == "1")
}

/// A Python interpreter that imports `faudes`.
#[derive(Clone, Debug)]
pub struct Oracle {
    python: PathBuf,
}

fn imports_faudes(python: &Path) -> Result<(), String> {
    let out = Command::new(python)
        .args(["-c", "import faudes"])
        .output()
        .map_err(|e| format!("cannot run {}: {e}", python.display()))?;
    if out.status.success() {
        Ok(())
    } else {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err.lines().last().unwrap_or("").trim();
        Err(format!(
            "{} cannot import faudes ({last})",
            python.display()
        ))
    }
}

impl Oracle {
    /// Finds the oracle Python: `$AVIARY_FAUDES_PYTHON` (which must then work), else
    /// `<repo>/.venv/bin/python` if it imports `faudes`.
    pub fn locate() -> Result<Oracle, OracleError> {
        if let Some(p) = std::env::var_os(PYTHON_VAR).filter(|p| !p.is_empty()) {
            let python = PathBuf::from(p);
            imports_faudes(&python)
                .map_err(|e| OracleError::Unavailable(format!("{PYTHON_VAR}: {e}")))?;
            return Ok(Oracle { python });
        }
        let python = repo_root().join(".venv/bin/python");
        if !python.exists() {
            return Err(OracleError::Unavailable(format!(
                "{PYTHON_VAR} is not set and {} does not exist",
                python.display()
            )));
        }
        imports_faudes(&python).map_err(OracleError::Unavailable)?;
        Ok(Oracle { python })
    }

    /// The oracle for a test: `None` (after printing [`SKIP_MESSAGE`] on standard error, past
    /// the test harness's capture, once per test binary) when it is not set up. The search runs
    /// once per process.
    ///
    /// # Panics
    /// Panics when the oracle is unavailable and `AVIARY_REQUIRE_ORACLE=1`.
    pub fn for_tests() -> Option<Oracle> {
        static FOUND: OnceLock<Result<Oracle, String>> = OnceLock::new();
        static SKIPPED: Once = Once::new();
        match FOUND.get_or_init(|| Oracle::locate().map_err(|e| e.to_string())) {
            Ok(o) => Some(o.clone()),
            Err(e) if required() => panic!("{REQUIRE_VAR}=1 but {e}"),
            Err(e) => {
                SKIPPED.call_once(|| {
                    // Written to the handle directly so that it shows even for passing tests.
                    let _ = writeln!(std::io::stderr(), "{SKIP_MESSAGE} ({e})");
                });
                None
            }
        }
    }

    /// The Python interpreter in use.
    pub fn python(&self) -> &Path {
        &self.python
    }

    /// Runs every job of `batch` in one Python process and returns the outcomes in job order
    /// (result generators parsed back into automata).
    ///
    /// On success the working directory is removed with the batch unless [`Batch::keep`] was
    /// called before; on any failure it stays for inspection.
    pub fn run(&self, batch: &mut Batch) -> Result<Vec<Outcome>, OracleError> {
        let asked = batch.keep;
        let jobs_path = batch.dir.join("jobs.json");
        let results_path = batch.dir.join("results.json");
        let jobs = serde_json::to_string_pretty(&batch.jobs).expect("jobs are plain JSON");
        std::fs::write(&jobs_path, jobs)
            .map_err(io_err(format!("cannot write {}", jobs_path.display())))?;
        let script = script_path();
        let out = Command::new(&self.python)
            .arg(&script)
            .arg(&jobs_path)
            .arg(&results_path)
            .output()
            .map_err(io_err(format!("cannot run {}", self.python.display())))?;
        if !out.status.success() {
            batch.keep();
            return Err(OracleError::Script {
                script: script.display().to_string(),
                status: out.status.to_string(),
                stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
            });
        }
        // Whatever goes wrong from here on, the files stay for inspection.
        batch.keep();
        let results_err = |message: String| OracleError::Results {
            path: results_path.display().to_string(),
            message,
        };
        let text =
            std::fs::read_to_string(&results_path).map_err(|e| results_err(e.to_string()))?;
        let mut outcomes: Vec<Outcome> =
            serde_json::from_str(&text).map_err(|e| results_err(e.to_string()))?;
        if outcomes.len() != batch.files.len() {
            return Err(results_err(format!(
                "{} results for {} jobs",
                outcomes.len(),
                batch.files.len()
            )));
        }
        for (o, files) in outcomes.iter_mut().zip(&batch.files) {
            if let (None, Some(path)) = (&o.error, &files.output) {
                let text = std::fs::read_to_string(path)
                    .map_err(io_err(format!("cannot read {}", path.display())))?;
                let a = des::format::faudes::parse(&text).map_err(|e| OracleError::Results {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?;
                o.output = Some(a);
            }
        }
        batch.keep = asked;
        Ok(outcomes)
    }
}

/// A libFAUDES operation the batch runner knows (see `tests/oracle/faudes_oracle.py`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Op {
    /// `Parallel` of all inputs (n-ary, left to right).
    Parallel,
    /// `Product` of two inputs (alphabet: the intersection).
    Product,
    /// `Project` (deterministic: the observer) onto these events.
    Project(Vec<String>),
    /// `Project` onto these events, then `StateMin`: the minimal projection, whose size is
    /// canonical (libFAUDES's `Project` alone may number more or fewer states than a plain
    /// observer subset construction).
    ProjectStateMin(Vec<String>),
    /// `SupCon(plant, spec)` with the plant's controllable events, after `InvProject` of the
    /// spec to the plant's alphabet.
    SupCon,
    /// `IsControllable(plant, candidate)`, the candidate lifted to the plant's alphabet.
    IsControllable,
    /// `IsNonblocking`.
    IsNonblocking,
    /// `LanguageEquality` of two inputs: [`Outcome::result`] on marked languages,
    /// [`Outcome::generated`] on generated languages (nondeterministic inputs are determinized
    /// first).
    LanguageEquality,
    /// `LanguageInclusion` of the first input's language in the second's, marked and generated.
    LanguageInclusion,
    /// `Deterministic` (subset construction).
    Deterministic,
    /// `StateMin`.
    StateMin,
    /// `Trim`.
    Trim,
    /// `LanguageEquality(A, Project(A, E_1) || ... || Project(A, E_n))` (issue 3's direct
    /// decomposability test); the composition is the result generator.
    DecomposableDirect(Vec<Vec<String>>),
    /// `Parallel` of all inputs with its counts and `IsNonblocking` of it in
    /// [`Outcome::result`] (issue 4).
    ParallelStats,
    /// Reads the input `.gen` file as a `System` and answers with what it holds in
    /// [`Outcome::generator`] (issue 13; the input is raw text, see [`Batch::push_text`]).
    Read,
}

impl Op {
    fn name(&self) -> &'static str {
        match self {
            Op::Parallel => "parallel",
            Op::Product => "product",
            Op::Project(_) => "project",
            Op::ProjectStateMin(_) => "project_statemin",
            Op::SupCon => "supcon",
            Op::IsControllable => "is_controllable",
            Op::IsNonblocking => "is_nonblocking",
            Op::LanguageEquality => "language_equality",
            Op::LanguageInclusion => "language_inclusion",
            Op::Deterministic => "deterministic",
            Op::StateMin => "statemin",
            Op::Trim => "trim",
            Op::DecomposableDirect(_) => "decomposable_direct",
            Op::ParallelStats => "parallel_stats",
            Op::Read => "read",
        }
    }

    fn arity(&self) -> Option<usize> {
        match self {
            Op::Parallel | Op::ParallelStats => None,
            Op::Product
            | Op::SupCon
            | Op::IsControllable
            | Op::LanguageEquality
            | Op::LanguageInclusion => Some(2),
            _ => Some(1),
        }
    }

    fn produces_generator(&self) -> bool {
        !matches!(
            self,
            Op::IsControllable
                | Op::IsNonblocking
                | Op::LanguageEquality
                | Op::LanguageInclusion
                | Op::Read
        )
    }
}

/// The files of one job.
#[derive(Clone, Debug, Default)]
pub struct JobFiles {
    /// The operation's name.
    pub op: String,
    /// The input `.gen` files.
    pub inputs: Vec<PathBuf>,
    /// Our result, compared by libFAUDES with its own.
    pub compare: Option<PathBuf>,
    /// libFAUDES's result.
    pub output: Option<PathBuf>,
}

/// libFAUDES's answer to one job. Fields that do not apply to the operation are `None`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(default)]
pub struct Outcome {
    /// The exception libFAUDES raised, if any (then every other field is `None`).
    pub error: Option<String>,
    /// A boolean answer: controllable, nonblocking, equal or included (marked languages),
    /// decomposable.
    pub result: Option<bool>,
    /// The same answer on generated languages (language equality, inclusion, decomposability).
    pub generated: Option<bool>,
    /// States of the result generator.
    pub states: Option<usize>,
    /// Transitions of the result generator.
    pub transitions: Option<usize>,
    /// Initial states of the result generator.
    pub initial: Option<usize>,
    /// Marked states of the result generator.
    pub marked: Option<usize>,
    /// Whether the result generator is deterministic.
    pub deterministic: Option<bool>,
    /// libFAUDES's `LanguageEquality` of its result and ours, marked languages.
    pub marked_equal: Option<bool>,
    /// The same on generated languages.
    pub generated_equal: Option<bool>,
    /// The result generator, read back.
    #[serde(skip)]
    pub output: Option<Automaton>,
    /// What a [`Op::Read`] job's file holds, as libFAUDES read it.
    pub generator: Option<ReadGenerator>,
}

/// A generator as libFAUDES's reader sees it ([`Op::Read`]). A state is labelled by its name,
/// or `#index` when it is anonymous; lists are in libFAUDES's order (by index, events by name).
#[derive(Clone, Debug, Default, Deserialize, PartialEq, Eq)]
pub struct ReadGenerator {
    /// The generator's name.
    pub name: String,
    /// The states' labels.
    pub states: Vec<String>,
    /// The events with their controllable and observable flags.
    pub events: Vec<(String, bool, bool)>,
    /// The transitions `(source, event, target)` by label.
    pub transitions: Vec<(String, String, String)>,
    /// The initial states' labels.
    pub initial: Vec<String>,
    /// The marked states' labels.
    pub marked: Vec<String>,
}

static BATCHES: AtomicUsize = AtomicUsize::new(0);

/// A set of jobs for one oracle run, with its working directory of `.gen` files (under the
/// system's temporary directory; removed when the batch is dropped, unless [`Batch::keep`] was
/// called, as [`Report`] does when there is a disagreement).
#[derive(Debug)]
pub struct Batch {
    dir: PathBuf,
    jobs: Vec<Value>,
    files: Vec<JobFiles>,
    keep: bool,
}

impl Batch {
    /// An empty batch whose files go to a fresh directory named after `label`.
    pub fn new(label: &str) -> Result<Batch, OracleError> {
        let n = BATCHES.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir()
            .join("aviary-oracle")
            .join(format!("{label}-{}-{n}", std::process::id()));
        if dir.exists() {
            std::fs::remove_dir_all(&dir)
                .map_err(io_err(format!("cannot clear {}", dir.display())))?;
        }
        std::fs::create_dir_all(&dir)
            .map_err(io_err(format!("cannot create {}", dir.display())))?;
        Ok(Batch {
            dir,
            jobs: Vec::new(),
            files: Vec::new(),
            keep: false,
        })
    }

    /// The working directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The number of jobs.
    pub fn len(&self) -> usize {
        self.jobs.len()
    }

    /// Whether there are no jobs.
    pub fn is_empty(&self) -> bool {
        self.jobs.is_empty()
    }

    /// The files of job `job`.
    pub fn files(&self, job: usize) -> &JobFiles {
        &self.files[job]
    }

    /// Keeps the working directory after the batch is dropped.
    pub fn keep(&mut self) {
        self.keep = true;
    }

    fn write_file(
        &mut self,
        job: usize,
        role: &str,
        a: &Automaton,
    ) -> Result<PathBuf, OracleError> {
        let path = self.dir.join(format!("job{job:05}-{role}.gen"));
        let text = des::format::faudes::write(a).map_err(|e| OracleError::Unwritable {
            automaton: a.name().to_string(),
            message: e.to_string(),
        })?;
        std::fs::write(&path, text).map_err(io_err(format!("cannot write {}", path.display())))?;
        Ok(path)
    }

    /// Adds a job on `inputs` (written as `.gen` files); returns its index.
    ///
    /// # Panics
    /// Panics when the number of inputs does not fit the operation (a bug of the test).
    pub fn push(&mut self, op: Op, inputs: &[&Automaton]) -> Result<usize, OracleError> {
        self.push_job(op, inputs, None)
    }

    /// Adds a job whose result libFAUDES also compares (marked and generated languages) with
    /// `ours`; returns its index.
    ///
    /// # Panics
    /// As [`Batch::push`], and when the operation produces no generator.
    pub fn push_compared(
        &mut self,
        op: Op,
        inputs: &[&Automaton],
        ours: &Automaton,
    ) -> Result<usize, OracleError> {
        assert!(
            op.produces_generator(),
            "{} has no result to compare",
            op.name()
        );
        self.push_job(op, inputs, Some(ours))
    }

    /// Adds a job on one input given as raw `.gen` text (for [`Op::Read`]); returns its index.
    pub fn push_text(&mut self, op: Op, text: &str) -> Result<usize, OracleError> {
        let job = self.jobs.len();
        let path = self.dir.join(format!("job{job:05}-in0.gen"));
        std::fs::write(&path, text).map_err(io_err(format!("cannot write {}", path.display())))?;
        self.jobs.push(json!({"op": op.name(), "inputs": [&path]}));
        self.files.push(JobFiles {
            op: op.name().to_string(),
            inputs: vec![path],
            ..JobFiles::default()
        });
        Ok(job)
    }

    fn push_job(
        &mut self,
        op: Op,
        inputs: &[&Automaton],
        ours: Option<&Automaton>,
    ) -> Result<usize, OracleError> {
        if let Some(k) = op.arity() {
            assert_eq!(inputs.len(), k, "{} takes {k} inputs", op.name());
        }
        assert!(!inputs.is_empty(), "{} needs inputs", op.name());
        let job = self.jobs.len();
        let mut files = JobFiles {
            op: op.name().to_string(),
            ..JobFiles::default()
        };
        for (i, a) in inputs.iter().enumerate() {
            files
                .inputs
                .push(self.write_file(job, &format!("in{i}"), a)?);
        }
        if let Some(a) = ours {
            files.compare = Some(self.write_file(job, "ours", a)?);
        }
        if op.produces_generator() {
            files.output = Some(self.dir.join(format!("job{job:05}-faudes.gen")));
        }
        let mut spec = json!({
            "op": op.name(),
            "inputs": files.inputs,
        });
        if let Some(p) = &files.compare {
            spec["compare"] = json!(p);
        }
        if let Some(p) = &files.output {
            spec["output"] = json!(p);
        }
        match &op {
            Op::Project(events) | Op::ProjectStateMin(events) => spec["events"] = json!(events),
            Op::DecomposableDirect(sets) => spec["event_sets"] = json!(sets),
            _ => {}
        }
        self.jobs.push(spec);
        self.files.push(files);
        Ok(job)
    }

    /// The paths and contents of job `job`'s files, for a disagreement report.
    pub fn describe(&self, job: usize) -> String {
        let f = &self.files[job];
        let mut s = format!("job {job} ({}):\n", f.op);
        let spec = serde_json::to_string(&self.jobs[job]).unwrap_or_default();
        s.push_str(&format!("  job: {spec}\n"));
        let all = f
            .inputs
            .iter()
            .chain(&f.compare)
            .chain(f.output.iter().filter(|p| p.exists()));
        for p in all {
            let text = std::fs::read_to_string(p).unwrap_or_else(|e| format!("(unreadable: {e})"));
            s.push_str(&format!("--- {}\n{}\n", p.display(), text.trim_end()));
        }
        s
    }
}

impl Drop for Batch {
    fn drop(&mut self) {
        if !self.keep {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// Disagreements between us and libFAUDES found in one batch.
#[derive(Debug, Default)]
pub struct Report {
    cases: usize,
    failures: Vec<(usize, String)>,
}

impl Report {
    /// An empty report.
    pub fn new() -> Self {
        Self::default()
    }

    /// Counts one compared case.
    pub fn case(&mut self) {
        self.cases += 1;
    }

    /// Records a disagreement on job `job`.
    pub fn disagree(&mut self, job: usize, what: impl Into<String>) {
        self.failures.push((job, what.into()));
    }

    /// Records a disagreement on job `job` unless `ok`.
    pub fn check(&mut self, job: usize, ok: bool, what: impl FnOnce() -> String) {
        if !ok {
            self.disagree(job, what());
        }
    }

    /// The number of cases counted.
    pub fn cases(&self) -> usize {
        self.cases
    }

    /// The disagreements so far.
    pub fn failures(&self) -> &[(usize, String)] {
        &self.failures
    }

    /// Prints the number of cases compared (on standard error, past the test harness's
    /// capture) and succeeds when there was no disagreement.
    ///
    /// # Panics
    /// Panics with every disagreement and the first ones' case files (kept on disk) otherwise.
    pub fn finish(self, what: &str, batch: &mut Batch) {
        let _ = writeln!(
            std::io::stderr(),
            "oracle: {what}: {} cases compared with libFAUDES, {} disagreements",
            self.cases,
            self.failures.len()
        );
        if self.failures.is_empty() {
            return;
        }
        batch.keep();
        let mut msg = format!(
            "{what}: {} disagreements with libFAUDES in {} cases (files kept in {}):\n",
            self.failures.len(),
            self.cases,
            batch.dir().display()
        );
        for (job, why) in &self.failures {
            msg.push_str(&format!("  job {job}: {why}\n"));
        }
        for (job, _) in self.failures.iter().take(3) {
            msg.push_str(&batch.describe(*job));
        }
        panic!("{msg}");
    }
}
