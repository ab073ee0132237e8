//! The SVG plots of a flight (the paper's section VI figures, redrawn from our run):
//! - `xy.svg`: the x-y paths of the leader and both followers, and for each formation the paths
//!   in the leader frame with both followers' polar partitions drawn;
//! - `regions.svg`: the ring and sector index of each follower against time (the paper's figure
//!   of traversed regions);
//! - `separation.svg`: the distance between the followers against time, with `d_safe` and
//!   `d_alarm` marked.
//!
//! Each plot is rendered into a string; the binary writes the files.

use anyhow::{Result, anyhow};
use formation::{Point, Region};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use sim::counterexample::CounterexampleFlight;
use sim::flight::Flight;
use sim::{Event, Phase};

const FOLLOWER: [RGBColor; 2] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40)];
const LEADER: RGBColor = RGBColor(40, 40, 40);
const GRID: [RGBColor; 2] = [RGBColor(190, 210, 235), RGBColor(240, 195, 195)];

fn err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("plot: {e}")
}

/// The bounding box of some points, padded by `pad` and made square-ish.
fn bounds(points: impl Iterator<Item = Point>, pad: f64) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in points {
        x0 = x0.min(p.x);
        x1 = x1.max(p.x);
        y0 = y0.min(p.y);
        y1 = y1.max(p.y);
    }
    if x0 > x1 {
        return ((-1.0, 1.0), (-1.0, 1.0));
    }
    ((x0 - pad, x1 + pad), (y0 - pad, y1 + pad))
}

/// A bounding box widened to a square around its centre (so that circles stay round).
fn square(((x0, x1), (y0, y1)): ((f64, f64), (f64, f64))) -> ((f64, f64), (f64, f64)) {
    let h = 0.5 * (x1 - x0).max(y1 - y0);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    ((cx - h, cx + h), (cy - h, cy + h))
}

/// A chart of the plots: metres or seconds against metres.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The legend of the labelled series, boxed, at `position`.
fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, position: SeriesLabelPosition) -> Result<()> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(position)
        .draw()
        .map_err(err)
}

/// The times of the alarm events of a flight.
fn alarms(flight: &Flight) -> Vec<f64> {
    flight
        .events
        .iter()
        .filter(|e| matches!(e.event, Event::Alarm { .. }))
        .map(|e| e.time)
        .collect()
}

/// The x-y figure.
pub fn xy(flight: &Flight) -> Result<String> {
    let phases = &flight.params.phases;
    let mut svg = String::new();
    {
        let width = 520 * (1 + phases.len() as u32);
        let root = SVGBackend::with_string(&mut svg, (width, 540)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let panels = root.split_evenly((1, 1 + phases.len()));
        absolute_panel(&panels[0], flight)?;
        for (p, phase) in phases.iter().enumerate() {
            let panel = Panel {
                title: format!(
                    "formation {} (t = {:.0} s), leader frame",
                    p + 1,
                    phase.start
                ),
                shade: &[],
                paths: true,
            };
            leader_frame_panel(&panels[p + 1], flight, p, phase, &panel)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

fn absolute_panel(area: &DrawingArea<SVGBackend, Shift>, flight: &Flight) -> Result<()> {
    let s = &flight.samples;
    let all = s
        .iter()
        .flat_map(|x| std::iter::once(x.leader).chain(x.followers.iter().copied()));
    let ((x0, x1), (y0, y1)) = bounds(all, 5.0);
    let mut chart = ChartBuilder::on(area)
        .caption("x-y plane", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .draw()
        .map_err(err)?;
    chart
        .draw_series(LineSeries::new(
            s.iter().map(|x| (x.leader.x, x.leader.y)),
            LEADER.stroke_width(2),
        ))
        .map_err(err)?
        .label("leader")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], LEADER));
    for (k, &c) in FOLLOWER.iter().enumerate() {
        // One path per phase: a phase switch may place the follower at its stated offset.
        for p in 0..flight.phases.len() {
            let pts: Vec<(f64, f64)> = s
                .iter()
                .filter(|x| x.phase == p)
                .map(|x| (x.followers[k].x, x.followers[k].y))
                .collect();
            let series = chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                .map_err(err)?;
            if p == 0 {
                series
                    .label(format!("follower {}", k + 1))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
            }
            if let Some(&first) = pts.first() {
                chart
                    .draw_series(std::iter::once(Circle::new(first, 4, c.filled())))
                    .map_err(err)?;
            }
        }
    }
    for t in alarms(flight) {
        if let Some(x) = s.iter().find(|x| x.time >= t) {
            for k in 0..2 {
                let p = x.followers[k];
                chart
                    .draw_series(std::iter::once(Cross::new(
                        (p.x, p.y),
                        6,
                        BLACK.stroke_width(2),
                    )))
                    .map_err(err)?;
            }
        }
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}

/// What a leader-frame panel shows besides the partitions: regions shaded per follower (the
/// view is then zoomed onto them and the paths), and whether the paths are drawn.
struct Panel<'a> {
    title: String,
    shade: &'a [Vec<Region>],
    paths: bool,
}

/// A polar cell of follower `k`'s partition as a polygon in the leader frame.
fn cell_outline(part: &formation::Partition, centre: Point, r: Region) -> Vec<(f64, f64)> {
    let b = part.bounds(r);
    let arc = |radius: f64, rev: bool| -> Vec<(f64, f64)> {
        let mut v: Vec<(f64, f64)> = (0..=12)
            .map(|m| {
                let t = b.theta_lo + (b.theta_hi - b.theta_lo) * m as f64 / 12.0;
                (centre.x + radius * t.cos(), centre.y + radius * t.sin())
            })
            .collect();
        if rev {
            v.reverse();
        }
        v
    };
    let mut pts = arc(b.r_lo, false);
    pts.extend(arc(b.r_hi, true));
    pts
}

/// Where a drawn panel put the followers: each one's samples of the phase as (time, pixel), and
/// the scale in pixels per metre.
struct PixelPaths {
    paths: Vec<Vec<(f64, (i32, i32))>>,
    per_metre: f64,
}

fn leader_frame_panel(
    area: &DrawingArea<SVGBackend, Shift>,
    flight: &Flight,
    p: usize,
    phase: &Phase,
    panel: &Panel,
) -> Result<PixelPaths> {
    let part = &flight.params.partition;
    let rm = part.r_max();
    let centres = &phase.desired;
    let ((x0, x1), (y0, y1)) = if panel.shade.iter().all(Vec::is_empty) {
        let corners = centres.iter().flat_map(|c| {
            [
                Point::new(c.x - rm, c.y - rm),
                Point::new(c.x + rm, c.y + rm),
            ]
        });
        bounds(corners, 2.0)
    } else {
        let cells = panel.shade.iter().enumerate().flat_map(|(k, rs)| {
            rs.iter()
                .flat_map(move |&r| cell_outline(part, centres[k], r))
                .map(|(x, y)| Point::new(x, y))
        });
        let paths = flight
            .samples
            .iter()
            .flat_map(|x| x.followers.iter().map(move |f| *f - x.leader));
        square(bounds(cells.chain(paths), 3.0))
    };
    let title = panel.title.clone();
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x - x_leader (m)")
        .y_desc("y - y_leader (m)")
        .draw()
        .map_err(err)?;
    // The shaded regions, under the partitions' lines: the last one of each follower darker.
    for (k, regions) in panel.shade.iter().enumerate() {
        for (i, &r) in regions.iter().enumerate() {
            let alpha = if i + 1 == regions.len() { 0.45 } else { 0.2 };
            chart
                .draw_series(std::iter::once(Polygon::new(
                    cell_outline(part, centres[k], r),
                    FOLLOWER[k].mix(alpha).filled(),
                )))
                .map_err(err)?;
        }
    }
    // The partitions: circles r_i and rays theta_j around each desired position.
    for (k, c) in centres.iter().enumerate() {
        let style = GRID[k].stroke_width(1);
        for i in 2..=part.n_r() {
            let r = part.radius(i);
            let pts: Vec<(f64, f64)> = (0..=120)
                .map(|m| {
                    let t = std::f64::consts::TAU * m as f64 / 120.0;
                    (c.x + r * t.cos(), c.y + r * t.sin())
                })
                .collect();
            chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(err)?;
        }
        for j in 1..part.n_theta() {
            let t = part.angle(j);
            let end = (c.x + rm * t.cos(), c.y + rm * t.sin());
            chart
                .draw_series(LineSeries::new(vec![(c.x, c.y), end], style))
                .map_err(err)?;
        }
    }
    chart
        .draw_series(std::iter::once(TriangleMarker::new(
            (0.0, 0.0),
            7,
            LEADER.filled(),
        )))
        .map_err(err)?;
    let per_metre =
        f64::from(chart.backend_coord(&(x0 + 1.0, y0)).0 - chart.backend_coord(&(x0, y0)).0);
    let mut pixels = Vec::new();
    for k in 0..2 {
        let c = FOLLOWER[k];
        let timed: Vec<(f64, (f64, f64))> = flight
            .samples
            .iter()
            .filter(|x| x.phase == p)
            .map(|x| {
                let d = x.followers[k] - x.leader;
                (x.time, (d.x, d.y))
            })
            .collect();
        pixels.push(
            timed
                .iter()
                .map(|&(t, xy)| (t, chart.backend_coord(&xy)))
                .collect(),
        );
        let pts: Vec<(f64, f64)> = timed.into_iter().map(|(_, xy)| xy).collect();
        if panel.paths {
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                .map_err(err)?
                .label(format!("follower {}", k + 1))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
            if let Some(&first) = pts.first() {
                chart
                    .draw_series(std::iter::once(Circle::new(first, 4, c.filled())))
                    .map_err(err)?;
            }
        }
        let d = centres[k];
        chart
            .draw_series(std::iter::once(Cross::new(
                (d.x, d.y),
                6,
                c.stroke_width(2),
            )))
            .map_err(err)?;
    }
    if panel.paths && !panel.shade.iter().all(Vec::is_empty) {
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    }
    Ok(PixelPaths {
        paths: pixels,
        per_metre,
    })
}

/// The figure of traversed regions: ring and sector index against time.
pub fn regions(flight: &Flight) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let panels = root.split_evenly((2, 1));
        let t_end = flight.params.end_time;
        let t0 = flight.params.phases[0].start;
        let part = &flight.params.partition;
        for (panel, (label, max, pick)) in panels.iter().zip([
            (
                "ring index i",
                part.rings(),
                (|r: &formation::Region| r.ring) as fn(&formation::Region) -> usize,
            ),
            ("sector index j", part.sectors(), |r: &formation::Region| {
                r.sector
            }),
        ]) {
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!("{label} of the traversed regions"),
                    ("sans-serif", 18),
                )
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(45)
                .build_cartesian_2d(t0..t_end, 0.0..(max as f64 + 1.0))
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(label)
                .draw()
                .map_err(err)?;
            for (k, &c) in FOLLOWER.iter().enumerate() {
                // A step plot: a corner wherever the index changes.
                let mut pts: Vec<(f64, f64)> = Vec::new();
                for s in &flight.samples {
                    let v = pick(&s.regions[k]) as f64;
                    if let Some(&(_, last)) = pts.last() {
                        if last != v {
                            pts.push((s.time, last));
                        }
                    }
                    pts.push((s.time, v));
                    if pts.len() >= 3 {
                        let n = pts.len();
                        // Drop the middle of three equal values: it is on a flat stretch.
                        if pts[n - 3].1 == v && pts[n - 2].1 == v {
                            pts.remove(n - 2);
                        }
                    }
                }
                chart
                    .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                    .map_err(err)?
                    .label(format!("follower {}", k + 1))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
            }
            for phase in flight.params.phases.iter().skip(1) {
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(phase.start, 0.0), (phase.start, max as f64 + 1.0)],
                        6,
                        4,
                        BLACK.stroke_width(1),
                    ))
                    .map_err(err)?;
            }
            for t in alarms(flight) {
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(t, 0.0), (t, max as f64 + 1.0)],
                        3,
                        3,
                        RGBColor(230, 140, 0).stroke_width(2),
                    ))
                    .map_err(err)?;
            }
            legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The separation figure.
pub fn separation(flight: &Flight) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let p = &flight.params;
        let t0 = p.phases[0].start;
        let top = flight
            .samples
            .iter()
            .map(|s| s.separation)
            .fold(p.d_alarm, f64::max)
            * 1.05;
        let mut chart = ChartBuilder::on(&root)
            .caption("distance between the followers", ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(t0..p.end_time, 0.0..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("separation (m)")
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                flight.samples.iter().map(|s| (s.time, s.separation)),
                LEADER.stroke_width(2),
            ))
            .map_err(err)?
            .label("real distance")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], LEADER));
        for (d, name, c) in [
            (p.d_safe, "d_safe", RGBColor(200, 0, 0)),
            (p.d_alarm, "d_alarm", RGBColor(230, 140, 0)),
        ] {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(t0, d), (p.end_time, d)],
                    8,
                    5,
                    c.stroke_width(2),
                ))
                .map_err(err)?
                .label(format!("{name} = {d} m"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
        }
        for t in alarms(flight) {
            if let Some(e) = flight.events.iter().find(|e| e.time >= t) {
                chart
                    .draw_series(std::iter::once(Circle::new(
                        (t, e.separation),
                        5,
                        RGBColor(230, 140, 0).filled(),
                    )))
                    .map_err(err)?;
            }
        }
        let (dmin, tmin) = flight.min_separation;
        chart
            .draw_series(std::iter::once(Cross::new(
                (tmin, dmin),
                6,
                BLACK.stroke_width(2),
            )))
            .map_err(err)?;
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The regions each follower visits in a counterexample's trace, in order of first visit (the
/// last is where the trace leaves it).
pub fn trace_regions(cx: &CounterexampleFlight) -> Vec<Vec<Region>> {
    (0..2)
        .map(|k| {
            let mut out: Vec<Region> = Vec::new();
            let all = std::iter::once(cx.script.initial[k])
                .chain(cx.script.steps.iter().map(|s| s.regions[k]));
            for r in all {
                if let Some(i) = out.iter().position(|&x| x == r) {
                    out.remove(i);
                }
                out.push(r);
            }
            out
        })
        .collect()
}

/// Size of the counterexample figures (a square leader-frame panel).
const CX_SIZE: (u32, u32) = (640, 640);

fn counterexample_panel(
    flight: &Flight,
    title: &str,
    shade: &[Vec<Region>],
    paths: bool,
) -> Result<(String, PixelPaths)> {
    let phase = &flight.params.phases[0];
    let mut svg = String::new();
    let pixels;
    {
        let root = SVGBackend::with_string(&mut svg, CX_SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let panel = Panel {
            title: title.to_string(),
            shade,
            paths,
        };
        pixels = leader_frame_panel(&root, flight, 0, phase, &panel)?;
        root.present().map_err(err)?;
    }
    Ok((svg, pixels))
}

/// The x-y figure of a counterexample flight: the leader frame zoomed onto the trace's regions
/// (shaded, each follower's last region darker), both partitions and both paths.
pub fn xy_counterexample(flight: &Flight, title: &str, shade: &[Vec<Region>]) -> Result<String> {
    Ok(counterexample_panel(flight, title, shade, true)?.0)
}

/// How many positions the animation interpolates between, at most.
const FRAMES: usize = 300;

/// The animated figure (SVG with SMIL, plays in a browser): the x-y figure's background without
/// the paths, each follower a dot moving along its path, follower 1 with a circle of radius
/// `d_safe`; the flight is played in 10 s (or in real time when shorter), looping.
pub fn animated(flight: &Flight, title: &str, shade: &[Vec<Region>]) -> Result<String> {
    let (svg, pixels) = counterexample_panel(flight, title, shade, false)?;
    let (Some(first), Some(last)) = (flight.samples.first(), flight.samples.last()) else {
        return Err(anyhow!("plot: the flight has no samples"));
    };
    let span = (last.time - first.time).max(1e-9);
    let duration = span.min(10.0);
    let mut moving = String::new();
    for (k, path) in pixels.paths.iter().enumerate() {
        let step = path.len().div_ceil(FRAMES).max(1);
        let frames: Vec<&(f64, (i32, i32))> =
            path.iter().step_by(step).chain(path.last()).collect();
        let key_times: Vec<String> = frames
            .iter()
            .map(|(t, _)| format!("{:.4}", ((t - first.time) / span).clamp(0.0, 1.0)))
            .collect();
        let xs: Vec<String> = frames.iter().map(|(_, (x, _))| x.to_string()).collect();
        let ys: Vec<String> = frames.iter().map(|(_, (_, y))| y.to_string()).collect();
        let RGBColor(r, g, b) = FOLLOWER[k];
        let anim = |attr: &str, values: &[String]| {
            format!(
                "<animate attributeName=\"{attr}\" dur=\"{duration:.2}s\" repeatCount=\"indefinite\" \
                 calcMode=\"linear\" keyTimes=\"{}\" values=\"{}\"/>",
                key_times.join(";"),
                values.join(";")
            )
        };
        let (x0, y0) = frames.first().map_or((0, 0), |f| f.1);
        moving += &format!(
            "<circle class=\"follower{}\" cx=\"{x0}\" cy=\"{y0}\" r=\"6\" fill=\"rgb({r},{g},{b})\">{}{}</circle>\n",
            k + 1,
            anim("cx", &xs),
            anim("cy", &ys)
        );
        if k == 0 {
            // Follower 2's dot inside this circle is a separation below d_safe.
            moving += &format!(
                "<circle class=\"d_safe\" cx=\"{x0}\" cy=\"{y0}\" r=\"{:.1}\" fill=\"none\" \
                 stroke=\"rgb(200,0,0)\" stroke-dasharray=\"4 3\">{}{}</circle>\n",
                flight.params.d_safe * pixels.per_metre,
                anim("cx", &xs),
                anim("cy", &ys)
            );
        }
    }
    let Some(end) = svg.rfind("</svg>") else {
        return Err(anyhow!("plot: the SVG backend wrote no closing tag"));
    };
    Ok(format!("{}{moving}{}", &svg[..end], &svg[end..]))
}
