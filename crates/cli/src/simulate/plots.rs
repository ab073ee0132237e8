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
use formation::Point;
use plotters::coord::Shift;
use plotters::prelude::*;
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
            leader_frame_panel(&panels[p + 1], flight, p, phase)?;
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
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(err)?;
    Ok(())
}

fn leader_frame_panel(
    area: &DrawingArea<SVGBackend, Shift>,
    flight: &Flight,
    p: usize,
    phase: &Phase,
) -> Result<()> {
    let part = &flight.params.partition;
    let rm = part.r_max();
    let centres = &phase.desired;
    let corners = centres.iter().flat_map(|c| {
        [
            Point::new(c.x - rm, c.y - rm),
            Point::new(c.x + rm, c.y + rm),
        ]
    });
    let ((x0, x1), (y0, y1)) = bounds(corners, 2.0);
    let title = format!(
        "formation {} (t = {:.0} s), leader frame",
        p + 1,
        phase.start
    );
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
    for k in 0..2 {
        let c = FOLLOWER[k];
        let pts: Vec<(f64, f64)> = flight
            .samples
            .iter()
            .filter(|x| x.phase == p)
            .map(|x| {
                let d = x.followers[k] - x.leader;
                (d.x, d.y)
            })
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
            .map_err(err)?;
        if let Some(&first) = pts.first() {
            chart
                .draw_series(std::iter::once(Circle::new(first, 4, c.filled())))
                .map_err(err)?;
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
    Ok(())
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
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(err)?;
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
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}
