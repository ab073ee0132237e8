//! The `verify` binary's code: arguments, loading, the run with its progress line, and the
//! outputs (table, JSON, proof files).

mod render;

use std::io::{IsTerminal as _, Write as _};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context as _, Result, anyhow};
use clap::Parser;
use formation::obligation::Obligation;
use formation::obligations::{self, Options};
use formation::scenario::Scenario;
use formation::witness::Witness;
use sim::counterexample::{Ending, Script, fly_script};
use sim::design::FormationDesign;

/// Verifies the proof obligations of a formation scenario.
#[derive(Parser, Debug)]
#[command(
    name = "verify",
    version,
    about = "Proves the obligations of DESIGN.md section 5 for a formation scenario (default: the paper's)"
)]
// The field docs are `verify --help`'s texts, where `<file stem>` is a placeholder, not HTML.
#[allow(rustdoc::invalid_html_tags)]
struct Args {
    /// Scenario files (TOML); the built-in paper scenario when none is given.
    models: Vec<PathBuf>,
    /// Worker threads of the closed-loop explorations (0: one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// State budget of each exploration; beyond it the verdict is unknown.
    #[arg(long)]
    max_states: Option<u64>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Only these obligations (repeatable or comma-separated), e.g. `collision-free`.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Fly every violated collision row's counterexample (as `simulate --counterexample` does)
    /// and add its classification (real, spurious, diverged) to the row's note.
    #[arg(long)]
    fly: bool,
    /// Write each model's JSON report, times redacted, to DIR/<file stem>.json.
    #[arg(long, value_name = "DIR")]
    write_proofs: Option<PathBuf>,
    /// Write the paper design's automata in the placeholder form of a design from files
    /// (`K_C.gen`, `K_F.gen`, `A_C1.gen`, `A_C2.gen`, over each model's partition) to
    /// DIR/<file stem>/, and verify nothing (`docs/verify.md`, "Your own design"); for a model
    /// naming the synthesized design also its local supervisors
    /// (`synthesized-<formation>-P<k>.gen`, docs/synthesis.md).
    #[arg(long, value_name = "DIR")]
    export: Option<PathBuf>,
    /// Write a certificate of every design's closed-loop rows that hold, one per design and
    /// formation, to DIR/<file stem>-<design>-<formation>.cert (`docs/certificates.md`).
    #[arg(long, value_name = "DIR")]
    certificates: Option<PathBuf>,
    /// Check every certificate in DIR with the independent checker (as `certify DIR` does)
    /// and verify nothing: exit code 0 when all are valid, 1 when one is not, 2 for bad input.
    #[arg(long, value_name = "DIR")]
    check_certificates: Option<PathBuf>,
    /// The memory budget.
    #[command(flatten)]
    memory: cli::budget::MemoryArgs,
    /// A distributed run of the closed-loop explorations (`docs/distributed.md`).
    #[command(flatten)]
    cluster: cli::cluster::ClusterArgs,
}

/// Bad input: exit code 2.
#[derive(Debug)]
struct BadInput(String);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// Runs `verify` and returns its exit code.
pub fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(a) => a,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    match run(&args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            let message = format!("{e:#}").replace(['\n', '\r'], " ");
            let _ = writeln!(std::io::stderr(), "verify: {message}");
            let bad = e.chain().any(|c| c.downcast_ref::<BadInput>().is_some());
            ExitCode::from(if bad { 2 } else { 1 })
        }
    }
}

fn load(path: &Path) -> Result<Scenario> {
    let text =
        std::fs::read_to_string(path).map_err(|e| BadInput(format!("{}: {e}", path.display())))?;
    let mut scenario =
        Scenario::parse(&text).map_err(|e| BadInput(format!("{}: {e}", path.display())))?;
    cli::designs::attach_file_designs(&mut scenario, path).map_err(|e| BadInput(e.to_string()))?;
    // The `[simulation]` table decides the gains obligation 7 checks: reject a bad one here.
    flown_gains(&scenario).map_err(|e| BadInput(format!("{}: {e}", path.display())))?;
    Ok(scenario)
}

/// The controller gains the simulator flies for this scenario: its `[simulation]` table, else
/// the paper's defaults (`sim::scenario::SimulationSpec::paper`).
fn flown_gains(s: &Scenario) -> std::result::Result<sim::Gains, sim::scenario::SpecError> {
    sim::scenario::SimulationSpec::from_scenario(s)?
        .unwrap_or_else(sim::scenario::SimulationSpec::paper)
        .gains(s)
}

/// For a violated collision row: its counterexample flown (`sim::counterexample`), in one
/// phrase for the note.
fn flown_note(scenario: &Scenario, row: &obligations::Row) -> Option<String> {
    let des::Verdict::Violated(w) = &row.verdict else {
        return None;
    };
    if row.obligation != Obligation::CollisionFree {
        return None;
    }
    let formation = row.formation.as_deref()?;
    let f = scenario.formations.iter().find(|f| f.name == formation)?;
    let design = FormationDesign::of(scenario, &row.design).ok()?;
    let flown = || -> std::result::Result<String, String> {
        if scenario.followers() != 2 {
            return Err("the simulator flies two followers".into());
        }
        let params = sim::scenario::SimulationSpec::from_scenario(scenario)
            .map_err(|e| e.to_string())?
            .unwrap_or_else(sim::scenario::SimulationSpec::paper)
            .flight_params(scenario)
            .map_err(|e| e.to_string())?;
        let desired: Vec<formation::Point> = f
            .offsets
            .iter()
            .map(|o| formation::Point::new(o[0], o[1]))
            .collect();
        let script = Script::of_witness(w, Ending::Collision).map_err(|e| e.to_string())?;
        let cx = fly_script(&params, &desired, &script, &design).map_err(|e| e.to_string())?;
        Ok(format!(
            "{}, min separation {:.2} m",
            cx.classification.word(),
            cx.min_separation.0
        ))
    };
    Some(match flown() {
        Ok(text) => format!("flown (simulate --counterexample collision-free:{formation}): {text}"),
        Err(e) => format!("not flown: {e}"),
    })
}

/// The obligations `--only` names.
fn parse_only(only: &[String]) -> Result<Vec<Obligation>> {
    only.iter()
        .map(|o| {
            o.parse().map_err(|_| {
                BadInput(format!(
                    "--only {o}: unknown obligation (known: {})",
                    Obligation::known()
                ))
                .into()
            })
        })
        .collect()
}

fn vertex_check(s: &Scenario) -> (des::Verdict<Witness>, u64) {
    let Ok(p) = s.partition() else {
        return (des::Verdict::Unknown("invalid partition".into()), 0);
    };
    // Exactly the gains `simulate` flies (checked on load, so an error cannot happen here).
    let gains = match flown_gains(s) {
        Ok(g) => g,
        Err(e) => return (des::Verdict::Unknown(e.to_string()), 0),
    };
    let r = sim::check_all(&p, s.safety.u_max, &gains);
    let verdict = r.verdict.map(|v| Witness {
        summary: v.to_string(),
        initial: None,
        steps: Vec::new(),
        loop_start: None,
        last_state: None,
        path: Vec::new(),
    });
    (verdict, r.conditions as u64)
}

fn run(args: &Args) -> Result<bool> {
    args.memory.apply();
    if let Some(dir) = &args.check_certificates {
        return certify::run_dir(dir, &mut std::io::stdout()).map_err(|e| anyhow!(BadInput(e)));
    }
    if args.certificates.is_some() && args.models.is_empty() {
        return Err(BadInput(
            "--certificates needs the scenario files on the command line (the certificates name them)"
                .into(),
        )
        .into());
    }
    let only = parse_only(&args.only)?;
    let models: Vec<(String, Scenario)> = if args.models.is_empty() {
        vec![("paper".to_string(), Scenario::paper())]
    } else {
        args.models
            .iter()
            .map(|p| {
                let stem = p
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .ok_or_else(|| {
                        anyhow!(BadInput(format!("{}: not a file name", p.display())))
                    })?;
                Ok((stem, load(p)?))
            })
            .collect::<Result<_>>()?
    };
    if let Some(dir) = &args.export {
        // Everything is rendered before anything is written.
        let mut rendered = Vec::new();
        for (stem, scenario) in &models {
            rendered.push((
                dir.join(stem),
                cli::designs::export(scenario, &dir.join(stem))
                    .map_err(|e| BadInput(e.to_string()))?,
            ));
        }
        for (sub, files) in &rendered {
            cli::files::write_all_in(sub, files).map_err(|e| anyhow!(e.to_string()))?;
            for (path, _) in files {
                println!("wrote {}", path.display());
            }
        }
        return Ok(true);
    }
    if let Some(dir) = &args.write_proofs {
        if !dir.is_dir() {
            return Err(
                BadInput(format!("--write-proofs {}: not a directory", dir.display())).into(),
            );
        }
    }
    let session = args
        .cluster
        .start(args.threads)
        .map_err(|e| anyhow!(BadInput(e)))?;
    let bar = progress_bar(args.json || !session.primary);
    let tick = |what: &str, states: u64| {
        if let Some(b) = &bar {
            b.set_message(format!("{what}: {states} states"));
            b.tick();
        }
    };
    let mut all_met = true;
    let mut reports = Vec::new();
    for (stem, scenario) in &models {
        let options = Options {
            threads: args.threads,
            max_states: args.max_states,
            only: only.clone(),
            progress: Some(&tick),
            vertex_conditions: Some(&vertex_check),
        };
        let mut report = obligations::run(scenario, &options)
            .with_context(|| format!("verifying {}", scenario.name))?;
        if args.fly {
            for row in &mut report.rows {
                if let Some(note) = flown_note(scenario, row) {
                    row.note = format!("{}; {note}", row.note);
                }
            }
        }
        all_met &= report.result;
        reports.push((stem.clone(), report));
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let primary = session.primary;
    session.finish().map_err(|e| anyhow!(e))?;
    if !primary {
        // Process 0 of the cluster prints and writes; the others only took part.
        return Ok(all_met);
    }
    if let Some(dir) = &args.certificates {
        let mut rendered = Vec::new();
        for ((stem, scenario), (path, (_, report))) in
            models.iter().zip(args.models.iter().zip(&reports))
        {
            rendered.extend(certificates(
                stem,
                scenario,
                path,
                report,
                args.threads,
                dir,
            )?);
        }
        cli::files::write_all_in(dir, &rendered).map_err(|e| anyhow!(e.to_string()))?;
        for (path, text) in &rendered {
            eprintln!("verify: wrote {} ({} bytes)", path.display(), text.len());
        }
    }
    if let Some(dir) = &args.write_proofs {
        for (stem, report) in &reports {
            let path = dir.join(format!("{stem}.json"));
            let text = render::proof_text(report);
            // Write to a temporary file first: no partial output on failure.
            let tmp = dir.join(format!(".{stem}.json.tmp"));
            std::fs::write(&tmp, &text).with_context(|| format!("writing {}", tmp.display()))?;
            std::fs::rename(&tmp, &path).with_context(|| format!("writing {}", path.display()))?;
        }
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        let value = if reports.len() == 1 {
            render::json(&reports[0].1, false)
        } else {
            serde_json::json!({
                "result": all_met,
                "models": reports.iter().map(|(_, r)| render::json(r, false)).collect::<Vec<_>>(),
            })
        };
        writeln!(out, "{}", serde_json::to_string_pretty(&value)?)?;
    } else {
        for (_, report) in &reports {
            write!(out, "{}", render::table(report))?;
        }
        writeln!(
            out,
            "{}",
            if all_met {
                "every verdict matches the model's expectations"
            } else {
                "SOME VERDICTS DO NOT MATCH THE MODEL'S EXPECTATIONS"
            }
        )?;
    }
    Ok(all_met)
}

/// The certificates of one model's report (`--certificates`): for every design whose closed
/// loop is built from `formation::closedloop` (not the synthesized one, whose rows are on its
/// supervised plant; a design from files' automata are embedded in its certificates) and every
/// formation,
/// the certificate of its closed-loop rows that hold (obligation 6), the certificate of its
/// obligation 5 when that holds and the design flies a decentralized closed loop, and that of
/// its obligation 3 when that holds and the design certifies it, rendered.
fn certificates(
    stem: &str,
    scenario: &Scenario,
    path: &Path,
    report: &obligations::Report,
    threads: usize,
    dir: &Path,
) -> Result<Vec<(PathBuf, Vec<u8>)>> {
    let bytes = std::fs::read(path).map_err(|e| BadInput(format!("{}: {e}", path.display())))?;
    let source = (path.display().to_string(), bytes);
    let config = checker::Config {
        threads,
        ..checker::Config::default()
    };
    let mut out = Vec::new();
    for design in &scenario.designs {
        if *design == formation::design::DesignName::Synthesized {
            out.extend(synthesized_certificates(
                stem, scenario, &source, report, &config, dir,
            )?);
            continue;
        }
        let files = match design {
            formation::design::DesignName::File(name) => scenario
                .attached(name)
                .map(formation::certificate::DesignFiles::of),
            _ => None,
        };
        let embed = |bytes: Vec<u8>| match &files {
            Some(f) => formation::certificate::embed(&bytes, f),
            None => bytes,
        };
        for f in &scenario.formations {
            // A row holds for this formation (the paper's obligation 5 is one row for all).
            let holding = |o: Obligation| holds_for(report, design, &f.name, o);
            let holds = closed_loop_holding(report, design, &f.name);
            let bisimilar = holding(formation::certificate::RELATION);
            let decomposable = holding(formation::certificate::SPLIT);
            if holds.is_empty() && !bisimilar && !decomposable {
                continue;
            }
            let g = scenario.geometry(f)?;
            let initial = formation::closedloop::all_safe_tuples(&g);
            let d = scenario.design(design)?;
            let name = format!("{stem}-{design}-{}", f.name);
            match decomposable
                .then(|| d.decomposable_certificate(&g, (&source.0, &source.1), &f.name, &config))
                .flatten()
            {
                None => {}
                Some(Err(e)) => eprintln!("verify: {e}"),
                Some(Ok(bytes)) => {
                    out.push((dir.join(format!("{name}-decomposable.cert")), embed(bytes)))
                }
            }
            let any = d.closed_loop(g, &initial)?;
            if !holds.is_empty() {
                let bytes = formation::with_width!(&any, cl => formation::certificate::write(
                    cl,
                    (&source.0, &source.1),
                    design.word(),
                    &f.name,
                    &holds,
                    &config,
                ))?;
                out.push((dir.join(format!("{name}.cert")), embed(bytes)));
            }
            let formation::closedloop::AnyClosedLoop::Narrow(cl) = &any else {
                if bisimilar {
                    // Obligation 5's certificate holds 64-bit closed-loop states only (the row
                    // itself is decided at any width).
                    eprintln!(
                        "verify: no certificate for {stem} / {design} / {} bisimilar: the closed \
                         loop is wider than 64 bits",
                        f.name
                    );
                }
                continue;
            };
            match d.decentralized(cl).filter(|_| bisimilar) {
                None => {}
                Some(Err(e)) => eprintln!(
                    "verify: no certificate for {stem} / {design} / {} bisimilar: {e}",
                    f.name
                ),
                Some(Ok(decentral)) => {
                    let bytes = formation::with_width!(&decentral, d => {
                        formation::certificate::write_bisimilar(
                            cl,
                            d,
                            (&source.0, &source.1),
                            design.word(),
                            &f.name,
                            &config,
                        )
                    })?;
                    out.push((dir.join(format!("{name}-bisimilar.cert")), embed(bytes)));
                }
            }
        }
    }
    Ok(out)
}

/// Whether `design`'s row of obligation `o` holds for `formation` in `report` (a row of no
/// formation, as the paper's obligation 5, is for every one).
fn holds_for(
    report: &obligations::Report,
    design: &formation::design::DesignName,
    formation: &str,
    o: Obligation,
) -> bool {
    report.rows.iter().any(|r| {
        &r.design == design
            && r.obligation == o
            && r.formation.as_deref().is_none_or(|x| x == formation)
            && r.verdict.holds()
    })
}

/// The closed-loop rows of `design` that hold for `formation` in `report` (obligation 6's,
/// in their order).
fn closed_loop_holding(
    report: &obligations::Report,
    design: &formation::design::DesignName,
    formation: &str,
) -> Vec<Obligation> {
    Obligation::CLOSED_LOOP
        .into_iter()
        .filter(|&o| holds_for(report, design, formation, o))
        .collect()
}

/// The synthesized design's certificates (`--certificates`): for every formation whose
/// closed-loop rows hold, the supervisor synthesized again (as the rows were) and the
/// certificate of those rows on the plant under it, with the supervisor.
fn synthesized_certificates(
    stem: &str,
    scenario: &Scenario,
    source: &(String, Vec<u8>),
    report: &obligations::Report,
    config: &checker::Config,
    dir: &Path,
) -> Result<Vec<(PathBuf, Vec<u8>)>> {
    let design = formation::design::DesignName::Synthesized;
    let mut out = Vec::new();
    for f in &scenario.formations {
        let holds = closed_loop_holding(report, &design, &f.name);
        if holds.is_empty() {
            continue;
        }
        let g = scenario.geometry(f)?;
        let initial = formation::closedloop::all_safe_tuples(&g);
        let team = formation::synthesis::synthesize_on(g, &initial, config)?;
        let bytes = formation::with_width!(&team, s => {
            formation::certificate::write_synthesized(
                s,
                (&source.0, &source.1),
                &f.name,
                &holds,
                config,
            )
        })?;
        out.push((dir.join(format!("{stem}-{design}-{}.cert", f.name)), bytes));
    }
    Ok(out)
}

fn progress_bar(json: bool) -> Option<indicatif::ProgressBar> {
    if json || !std::io::stderr().is_terminal() {
        return None;
    }
    let b = indicatif::ProgressBar::new_spinner();
    b.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {elapsed} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    Some(b)
}
