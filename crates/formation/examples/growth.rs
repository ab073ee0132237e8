//! State-space growth of the refined closed loop (issue 5, "Benchmarks on state-space growth";
//! DESIGN.md sections 6 and 9): reachable states, transitions, seconds, states per second and
//! bytes per state of obligation 6's run (exploration from every safe initial tuple, then
//! nonblocking and convergence over the reverse adjacency of the reachable states), over `n_r`,
//! `n_theta` and `N` (2 to 5, wide states from 4 on), on 1 and 2 threads, for the corrected
//! design (and the paper's on the N = 2 grid and a few N = 3 to 5 points).
//!
//! ```text
//! cargo run --release -p formation --example growth -- [OUT_DIR] [--quick] [--reps K]
//! ```
//!
//! writes `OUT_DIR/growth.md` (default `benches/formation`) and `OUT_DIR/growth.svg` (states
//! against regions per follower, one series per `N`). `--quick` runs a small grid (a smoke
//! test); `--reps K` repeats every run `K` times and reports the median seconds.
//!
//! Every point is a scenario written as TOML and loaded with [`Scenario::parse`], so it passes
//! the scenario validation; [`parameters`] says how `d_alarm` and the offsets follow from the
//! partition.

// The binaries' allocator (`cli`), so that this measures what they run.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use std::fmt::Write as _;
use std::process::ExitCode;
use std::time::Instant;

use formation::closedloop::all_safe_tuples;
use formation::design::DesignName as Design;
use formation::obligations::check_closed_loop;
use formation::scenario::Scenario;
use formation::with_width;
use formation::{FormationError, Partition};
use plotters::prelude::*;

/// The control horizon `R_m` (the paper's 50 m) for every point.
const R_MAX: f64 = 50.0;
/// `d_safe` for every point (the paper scenario's 3 m).
const D_SAFE: f64 = 3.0;
/// Margin added above each bound the validation demands.
const MARGIN: f64 = 1.0;

/// The desired offsets before scaling: the paper's phase 1 (N = 2), the triangle of
/// `models/three.toml` (N = 3), a square (N = 4), a pentagon of radius 28 m (N = 5).
fn base_offsets(n: usize) -> Vec<[f64; 2]> {
    match n {
        2 => vec![[12.0, 10.0], [-12.0, -10.0]],
        3 => vec![[0.0, 20.0], [-20.0, -10.0], [20.0, -10.0]],
        4 => vec![[20.0, 20.0], [-20.0, 20.0], [-20.0, -20.0], [20.0, -20.0]],
        _ => (0..n)
            .map(|k| {
                let a =
                    std::f64::consts::FRAC_PI_2 + 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                [28.0 * a.cos(), 28.0 * a.sin()]
            })
            .collect(),
    }
}

/// The thresholds and offsets of one point, derived from the partition so that the scenario
/// validation passes: `d_alarm = d_safe + D_max + 1 m` (the validation wants `d_alarm - d_safe`
/// above the largest region diameter `D_max`), and the base offsets scaled by
/// `s = max(1, (d_alarm + 2 r_1 + 1 m) / d_min)` where `r_1 = R_m / (n_r - 1)` is the
/// first-circle radius and `d_min` the smallest distance between two base offsets (the
/// validation wants the first circles at least `d_alarm` apart, so the formation raises no
/// alarm). Returns `(d_alarm, scale, offsets)`.
fn parameters(p: &Partition, n: usize) -> (f64, f64, Vec<[f64; 2]>) {
    let d_alarm = D_SAFE + p.max_diameter() + MARGIN;
    let base = base_offsets(n);
    let d_min = (0..n)
        .flat_map(|k| (k + 1..n).map(move |l| (k, l)))
        .map(|(k, l)| (base[k][0] - base[l][0]).hypot(base[k][1] - base[l][1]))
        .fold(f64::INFINITY, f64::min);
    let r1 = p.r_max() / (p.n_r() - 1) as f64;
    let scale = ((d_alarm + 2.0 * r1 + MARGIN) / d_min).max(1.0);
    let offsets = base.iter().map(|o| [o[0] * scale, o[1] * scale]).collect();
    (d_alarm, scale, offsets)
}

/// The scenario of one point, through the loader (and so its validation).
fn scenario(n_r: usize, n_theta: usize, n: usize) -> Result<(Scenario, f64), FormationError> {
    let p = Partition::new(R_MAX, n_r, n_theta)?;
    let (d_alarm, scale, offsets) = parameters(&p, n);
    let list = |v: &[[f64; 2]]| {
        v.iter()
            .map(|o| format!("[{:?}, {:?}]", o[0], o[1]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    // The initial offsets only have to lie inside the horizon: obligation 6 starts from every
    // safe tuple of regions.
    let initial = vec![[1.0, 1.0]; n];
    let text = format!(
        "name = \"growth\"\ndesigns = [\"paper\", \"corrected\"]\n\
         [partition]\nr_max = {R_MAX:?}\nn_r = {n_r}\nn_theta = {n_theta}\n\
         [safety]\nd_safe = {D_SAFE:?}\nd_alarm = {d_alarm:?}\nu_max = 1.5\n\
         [[formation]]\nname = \"f\"\noffsets = [{}]\ninitial = [{}]\n",
        list(&offsets),
        list(&initial)
    );
    Ok((Scenario::parse(&text)?, scale))
}

/// One measured point.
struct Sample {
    design: Design,
    n: usize,
    n_r: usize,
    n_theta: usize,
    regions: usize,
    d_alarm: f64,
    scale: f64,
    threads: usize,
    /// 64-bit words per packed state.
    words: usize,
    states: u64,
    transitions: u64,
    /// Median over the repetitions of the checker's seconds (exploration + graph phase).
    seconds: f64,
    /// Median seconds including building the closed loop.
    total: f64,
    bytes_per_state: f64,
    verdicts: String,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn measure(
    design: Design,
    n: usize,
    n_r: usize,
    n_theta: usize,
    threads: usize,
    reps: usize,
) -> Result<Sample, FormationError> {
    let (s, scale) = scenario(n_r, n_theta, n)?;
    let f = &s.formations[0];
    let mut seconds = Vec::new();
    let mut total = Vec::new();
    let mut last = None;
    for _ in 0..reps {
        let t = Instant::now();
        let g = s.geometry(f)?;
        let initial = all_safe_tuples(&g);
        let any = design
            .builtin()
            .expect("a built-in design")
            .closed_loop(g, &initial)?;
        // What the table needs of the report, whatever the closed loop's state type.
        let r = with_width!(&any, cl => {
            let r = check_closed_loop(cl, threads, None, None)?;
            let word = |v: Option<&checker::PropertyVerdict<_>>| v.map_or("-", |v| v.word());
            let verdicts = format!(
                "{}/{}/{}/{}",
                word(r.invariant("collision-free")),
                r.deadlock.word(),
                word(r.nonblocking.as_ref()),
                word(r.convergence.as_ref())
            );
            (r.stats, verdicts, any.words())
        });
        total.push(t.elapsed().as_secs_f64());
        seconds.push(r.0.seconds);
        last = Some(r);
    }
    let (stats, verdicts, words) = last.expect("reps >= 1");
    Ok(Sample {
        design,
        n,
        n_r,
        n_theta,
        regions: s.partition()?.num_regions(),
        d_alarm: s.safety.d_alarm,
        scale,
        threads: stats.threads,
        words,
        states: stats.states,
        transitions: stats.transitions,
        seconds: median(seconds),
        total: median(total),
        bytes_per_state: stats.bytes_per_state,
        verdicts,
    })
}

/// The points to run: `(design, N, n_r, n_theta)`, each on 1 and 2 threads.
fn grid(quick: bool) -> Vec<(Design, usize, usize, usize)> {
    let mut out = Vec::new();
    let mut push = |d: Design, n, r, t| {
        if !out.contains(&(d.clone(), n, r, t)) {
            out.push((d, n, r, t));
        }
    };
    let (rs, ts): (&[usize], &[usize]) = if quick {
        (&[6, 11], &[9, 17])
    } else {
        (&[6, 9, 11, 13, 16, 21], &[9, 13, 17, 21, 25, 33])
    };
    for &r in rs {
        for &t in ts {
            push(Design::Corrected, 2, r, t);
        }
    }
    if !quick {
        for r in 6..=21 {
            push(Design::Corrected, 2, r, 17);
        }
        for t in 9..=33 {
            push(Design::Corrected, 2, 11, t);
        }
    }
    for &r in rs {
        for &t in ts {
            push(Design::Paper, 2, r, t);
        }
    }
    let three: &[(usize, usize)] = if quick {
        &[(6, 9)]
    } else {
        &[(6, 9), (6, 13), (9, 9), (6, 17)]
    };
    for &(r, t) in three {
        push(Design::Corrected, 3, r, t);
    }
    push(Design::Paper, 3, 6, 9);
    if !quick {
        push(Design::Paper, 3, 6, 13);
        // Four and five followers on coarse partitions (wide states).
        for (n, r, t) in [(4, 3, 5), (4, 4, 5), (4, 3, 9), (5, 3, 5)] {
            push(Design::Corrected, n, r, t);
            push(Design::Paper, n, r, t);
        }
    }
    out
}

fn table(samples: &[Sample], command: &str, reps: usize) -> Result<String, std::fmt::Error> {
    let mut md = String::new();
    writeln!(
        md,
        "# State-space growth of the refined closed loop\n\n\
         Generated by `{command}` (release build). One row per run of obligation 6 \
         (`formation::obligations::check_closed_loop`): BFS from every tuple of regions that is \
         not a collision pair, then nonblocking and convergence over the reverse adjacency of the \
         reachable states (no forward graph). Seconds are the checker's own (exploration and \
         properties; \"total\" adds building the closed loop), wall clock on a 2-core machine \
         shared with other work, so they are noisy; {}. Bytes per state: the checker's peak \
         (the larger of the exploration's visited set and state table, and the properties' \
         index and adjacency) over the states. \"words\": 64-bit words per packed state. \
         \"verdicts\": collision-free / deadlock-free / nonblocking / convergence.\n\n\
         Parameters: R_m = {R_MAX} m, d_safe = {D_SAFE} m, `d_alarm = d_safe + D_max + {MARGIN} m` \
         where D_max is the partition's largest region diameter (the scenario validation wants \
         d_alarm - d_safe > D_max). Desired offsets: the paper's phase 1 (N = 2), the triangle of \
         `models/three.toml` (N = 3), a 40 m square (N = 4), a pentagon of radius 28 m (N = 5), multiplied by \
         `scale = max(1, (d_alarm + 2 r_1 + {MARGIN} m) / d_min)` with r_1 = R_m / (n_r - 1) the \
         first-circle radius and d_min the smallest distance between two desired positions \
         (the validation wants the first circles at least d_alarm apart). Every point is \
         loaded through `Scenario::parse`, so it passes the validation.\n",
        if reps > 1 {
            format!("median of {reps} runs")
        } else {
            "one run each".to_string()
        }
    )?;
    writeln!(
        md,
        "| design | N | n_r | n_theta | regions | d_alarm | scale | threads | words | states | \
         transitions | seconds | total s | states/s | bytes/state | verdicts |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )?;
    for s in samples {
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {:.1} | {:.2} | {} | {} | {} | {} | {:.2} | {:.2} | \
             {:.0} | {:.1} | {} |",
            s.design.word(),
            s.n,
            s.n_r,
            s.n_theta,
            s.regions,
            s.d_alarm,
            s.scale,
            s.threads,
            s.words,
            s.states,
            s.transitions,
            s.seconds,
            s.total,
            s.states as f64 / s.seconds.max(1e-9),
            s.bytes_per_state,
            s.verdicts
        )?;
    }
    Ok(md)
}

fn plot(samples: &[Sample], path: &str) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let max_regions = samples.iter().map(|s| s.regions).max().unwrap_or(1) as f64;
    let max_states = samples.iter().map(|s| s.states).max().unwrap_or(10) as f64;
    let min_states = samples.iter().map(|s| s.states).min().unwrap_or(1).max(1) as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "reachable states of the refined closed loop (obligation 6, 1 thread)",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d(
            0.0..max_regions * 1.05,
            (min_states / 2.0..max_states * 2.0).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("regions per follower (n_r - 1)(n_theta - 1)")
        .y_desc("reachable states (log)")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    for (n, color) in [(2usize, BLUE), (3, RED), (4, GREEN), (5, MAGENTA)] {
        for design in [Design::Corrected, Design::Paper] {
            let mut pts: Vec<(f64, f64)> = samples
                .iter()
                .filter(|s| s.n == n && s.threads == 1 && s.design == design)
                .map(|s| (s.regions as f64, s.states as f64))
                .collect();
            if pts.is_empty() {
                continue;
            }
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let label = format!("N = {n}, {}", design.word());
            if design == Design::Corrected {
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))?
                    .label(label)
                    .legend(move |(x, y)| Circle::new((x, y), 4, color.filled()));
            } else {
                chart
                    .draw_series(pts.iter().map(|&p| Cross::new(p, 5, color.stroke_width(2))))?
                    .label(label)
                    .legend(move |(x, y)| Cross::new((x, y), 5, color.stroke_width(2)));
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE)
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn run() -> Result<(), String> {
    let mut out = "benches/formation".to_string();
    let mut quick = false;
    let mut reps = 1usize;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--quick" => quick = true,
            "--reps" => {
                reps = args
                    .next()
                    .and_then(|v| v.parse().ok())
                    .filter(|&k| k >= 1)
                    .ok_or("--reps needs a positive integer")?;
            }
            s if s.starts_with('-') => return Err(format!("unknown option '{s}'")),
            s => out = s.to_string(),
        }
    }
    let mut samples = Vec::new();
    let mut skipped = Vec::new();
    let t0 = Instant::now();
    for (design, n, n_r, n_theta) in grid(quick) {
        for threads in [1, 2] {
            // A point the crate cannot build or check is listed under the table, not fatal:
            // the others still make the table.
            let s = match measure(design.clone(), n, n_r, n_theta, threads, reps) {
                Ok(s) => s,
                Err(e) => {
                    let why = format!("{} N={n} n_r={n_r} n_theta={n_theta}: {e}", design.word());
                    eprintln!("skipped {why}");
                    skipped.push(why);
                    break;
                }
            };
            eprintln!(
                "[{:6.1} s] {} N={n} n_r={n_r} n_theta={n_theta} threads={threads}: {} states, \
                 {:.2} s, {}",
                t0.elapsed().as_secs_f64(),
                design.word(),
                s.states,
                s.seconds,
                s.verdicts
            );
            samples.push(s);
        }
    }
    let mut command = "cargo run --release -p formation --example growth --".to_string();
    if quick {
        command.push_str(" --quick");
    }
    if reps > 1 {
        command.push_str(&format!(" --reps {reps}"));
    }
    command.push_str(&format!(" {out}"));
    let mut md = table(&samples, &command, reps).map_err(|e| e.to_string())?;
    if !skipped.is_empty() {
        md.push_str("\nNot measured (the closed loop cannot be built):\n\n");
        for why in &skipped {
            md.push_str(&format!("- {why}\n"));
        }
    }
    std::fs::create_dir_all(&out).map_err(|e| format!("{out}: {e}"))?;
    let svg = format!("{out}/growth.svg");
    plot(&samples, &svg).map_err(|e| format!("{svg}: {e}"))?;
    let path = format!("{out}/growth.md");
    std::fs::write(&path, md).map_err(|e| format!("{path}: {e}"))?;
    eprintln!(
        "wrote {path} and {svg} in {:.0} s",
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("growth: {e}");
            ExitCode::from(2)
        }
    }
}
