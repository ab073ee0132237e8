//! `simulate`: flies a scenario's formations (by default the paper's section VI scenario), checks
//! the trace against the verified closed loop, and writes `trace.csv` and SVG plots (see
//! `docs/simulate.md`).

mod counterexample;
mod csv;
mod plots;
mod summary;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;
use formation::design::DesignName;
use formation::scenario::{PAPER_TOML, Scenario};
use sim::design::FormationDesign;
use sim::scenario::SimulationSpec;
use sim::{FlightError, fly, trace};

use cli::files::InputError;

/// Command-line arguments.
#[derive(Parser, Debug)]
#[command(
    name = "simulate",
    about = "Fly a formation scenario (default: the paper's section VI), check the trace against \
             the verified closed loop, write trace.csv and SVG plots"
)]
struct Args {
    /// The scenario file (TOML, the format `verify` reads plus a `[simulation]` table);
    /// without one, the built-in paper scenario.
    scenario: Option<PathBuf>,
    /// Where to write trace.csv, xy.svg, regions.svg and separation.svg.
    #[arg(long, default_value = "simulate-out")]
    out: PathBuf,
    /// Fly this design instead of the scenario's (`paper`, `corrected`, or one of the
    /// scenario's designs from files).
    #[arg(long)]
    design: Option<String>,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    json: bool,
    /// Write no files (print the summary only).
    #[arg(long)]
    no_files: bool,
    /// Write the SVG plots only, not trace.csv (how `docs/img/` is regenerated).
    #[arg(long)]
    plots_only: bool,
    /// Fly the counterexample `verify` finds for this closed-loop row of the design instead of
    /// the scenario (the formation defaults to the first); writes cx-xy.svg,
    /// cx-separation.svg and cx-flight.svg (animated).
    #[arg(long, value_name = "OBLIGATION[:FORMATION]")]
    counterexample: Option<String>,
}

/// What was loaded: the scenario, its simulation table, and a name for messages.
struct Loaded {
    scenario: Scenario,
    spec: SimulationSpec,
    source: String,
}

fn load(path: Option<&Path>) -> Result<Loaded, InputError> {
    let Some(path) = path else {
        let spec = SimulationSpec::parse(PAPER_TOML)
            .ok()
            .flatten()
            .unwrap_or_else(SimulationSpec::paper);
        return Ok(Loaded {
            scenario: Scenario::paper(),
            spec,
            source: "the built-in paper scenario".into(),
        });
    };
    let text =
        fs::read_to_string(path).map_err(|e| InputError::new(path, format!("cannot read: {e}")))?;
    let at = |line: Option<usize>, message: String| InputError {
        file: path.to_path_buf(),
        line,
        message,
    };
    let spec = SimulationSpec::parse(&text)
        .map_err(|e| at(e.line, e.message))?
        .unwrap_or_default();
    let mut scenario = Scenario::parse(&text).map_err(|e| match e {
        formation::FormationError::Parse { line, message } => at(line, message),
        other => at(None, other.to_string()),
    })?;
    cli::designs::attach_file_designs(&mut scenario, path)?;
    Ok(Loaded {
        scenario,
        spec,
        source: path.display().to_string(),
    })
}

/// Runs the command; the exit code follows DESIGN.md section 8.
pub fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(Failure::Input(e)) => {
            eprintln!("simulate: {e}");
            ExitCode::from(2)
        }
        Err(Failure::Other(e)) => {
            eprintln!("simulate: {e:#}");
            ExitCode::from(1)
        }
    }
}

enum Failure {
    Input(InputError),
    Other(anyhow::Error),
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Failure::Other(e)
    }
}

fn run(args: &Args) -> Result<bool, Failure> {
    let loaded = load(args.scenario.as_deref()).map_err(Failure::Input)?;
    let file = args
        .scenario
        .clone()
        .unwrap_or_else(|| PathBuf::from("models/paper.toml"));
    let bad = |m: String| Failure::Input(InputError::new(&file, m));
    let params = loaded
        .spec
        .flight_params(&loaded.scenario)
        .map_err(|e| bad(e.to_string()))?;
    let design = match &args.design {
        Some(word) => cli::designs::named(&loaded.scenario, word).map_err(bad)?,
        None => loaded
            .spec
            .design_for(&loaded.scenario)
            .map_err(|e| bad(e.to_string()))?,
    };
    let vertex = sim::check_all(&params.partition, params.u_max, &params.gains);
    if let Some(text) = &args.counterexample {
        if !vertex.verdict.holds() {
            return Err(bad(format!(
                "the controller gains fail their vertex conditions ({}): nothing is flown",
                vertex.verdict.word()
            )));
        }
        let request = counterexample::request(text, &loaded.scenario).map_err(bad)?;
        return fly_counterexample(args, &loaded, &params, design, request, &file);
    }
    let mut s = summary::Summary::new(&loaded, design.clone(), &params, &vertex);
    if !vertex.verdict.holds() {
        // The abstraction's transitions are not real without the vertex conditions: no flight.
        s.print(args.json);
        return Ok(false);
    }
    let d = FormationDesign::of(&loaded.scenario, &design).map_err(|e| bad(e.to_string()))?;
    let flight = fly(&params, &d).map_err(|e| match e {
        FlightError::Parameter(_) | FlightError::OutsideHorizon { .. } => bad(e.to_string()),
        other => Failure::Other(anyhow::Error::new(other).context("the flight failed")),
    })?;
    let verdict = trace::check(&flight, &d);
    s.flight(&flight, &verdict);
    if !args.no_files {
        let mut files = vec![
            ("xy.svg", plots::xy(&flight)?),
            ("regions.svg", plots::regions(&flight)?),
            ("separation.svg", plots::separation(&flight)?),
        ];
        if !args.plots_only {
            files.insert(0, ("trace.csv", csv::trace(&flight)));
        }
        fs::create_dir_all(&args.out)
            .with_context(|| format!("cannot create {}", args.out.display()))?;
        for (name, text) in &files {
            let path = args.out.join(name);
            write_atomically(&path, text)?;
            s.wrote(&path);
        }
    }
    s.print(args.json);
    Ok(s.ok())
}

/// `--counterexample`: flies the row's counterexample and reports it; `Ok(true)` whatever the
/// classification (the flight ran), bad input when the row has no counterexample.
fn fly_counterexample(
    args: &Args,
    loaded: &Loaded,
    params: &sim::FlightParams,
    design: DesignName,
    request: counterexample::Request,
    file: &Path,
) -> Result<bool, Failure> {
    let flown = counterexample::fly(&loaded.scenario, params, design, request)
        .map_err(|m| Failure::Input(InputError::new(file, m)))?;
    let mut lines = counterexample::text(&flown, &loaded.source);
    let mut json = counterexample::json(&flown);
    if !args.no_files {
        let f = &flown.flight.flight;
        let regions = plots::trace_regions(&flown.flight);
        let title = format!(
            "{} ({}, {}): {}, leader frame",
            flown.request.obligation,
            flown.design.word(),
            flown.request.formation,
            flown.flight.classification.word()
        );
        let files = [
            ("cx-xy.svg", plots::xy_counterexample(f, &title, &regions)?),
            ("cx-separation.svg", plots::separation(f)?),
            ("cx-flight.svg", plots::animated(f, &title, &regions)?),
        ];
        fs::create_dir_all(&args.out)
            .with_context(|| format!("cannot create {}", args.out.display()))?;
        for (name, text) in &files {
            let path = args.out.join(name);
            write_atomically(&path, text)?;
            counterexample::wrote(&mut lines, &mut json, &path);
        }
    }
    if args.json {
        println!("{json}");
    } else {
        for l in &lines {
            println!("{l}");
        }
    }
    Ok(true)
}

/// Writes `text` to a temporary file beside `path`, then renames it into place.
fn write_atomically(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("tmp");
    fs::write(&tmp, text).with_context(|| format!("cannot write {}", tmp.display()))?;
    fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}
