//! `simulate --counterexample OBLIGATION[:FORMATION]`: the counterexample `verify` finds for a
//! closed-loop row, found again (`formation::obligations::closed_loop_counterexample`), flown
//! from the points of closest approach of its initial regions (`sim::counterexample`), and
//! reported event by event with its classification (real, spurious, diverged); plots of the
//! flight (see `docs/simulate.md`).

use std::path::Path;

use des::Verdict;
use formation::Point;
use formation::design::DesignName;
use formation::obligation::Obligation;
use formation::obligations::closed_loop_counterexamples;
use formation::scenario::Scenario;
use serde_json::{Value, json};
use sim::counterexample::{
    BLOCKING_FLIGHT, Classification, CounterexampleFlight, Ending, HOVER_AFTER, LAPS, Script,
};
use sim::design::FormationDesign;
use sim::flight::FlightParams;

/// The row a counterexample flight asks for.
pub struct Request {
    /// The closed-loop obligation (one of [`Obligation::CLOSED_LOOP`]).
    pub obligation: Obligation,
    /// The formation's name.
    pub formation: String,
}

/// Reads `OBLIGATION[:FORMATION]` against the scenario (the formation defaults to the first);
/// the message says what is wrong.
pub fn request(text: &str, scenario: &Scenario) -> Result<Request, String> {
    let (obligation, formation) = match text.split_once(':') {
        Some((o, f)) => (o, Some(f)),
        None => (text, None),
    };
    let known = obligation.parse::<Obligation>();
    let Some(obligation) = known.clone().ok().filter(|o| o.is_closed_loop()) else {
        let flyable = Obligation::CLOSED_LOOP.map(Obligation::name);
        return Err(if known.is_ok() {
            format!(
                "--counterexample: obligation '{obligation}' has no flight (only the closed-loop \
                 obligations do: {})",
                flyable.join(", ")
            )
        } else {
            format!(
                "--counterexample: unknown obligation '{obligation}' (one of: {})",
                flyable.join(", ")
            )
        });
    };
    let formation = match formation {
        Some(f) => f.to_string(),
        None => scenario
            .formations
            .first()
            .map(|f| f.name.clone())
            .ok_or("the scenario has no formation")?,
    };
    if !scenario.formations.iter().any(|f| f.name == formation) {
        let known: Vec<&str> = scenario
            .formations
            .iter()
            .map(|f| f.name.as_str())
            .collect();
        return Err(format!(
            "--counterexample: the scenario has no formation '{formation}' (it has: {})",
            known.join(", ")
        ));
    }
    if scenario.followers() != 2 {
        return Err(format!(
            "--counterexample: the simulator flies two followers, the scenario has {}",
            scenario.followers()
        ));
    }
    Ok(Request {
        obligation,
        formation,
    })
}

/// A flown counterexample with what names it.
pub struct Flown {
    /// The row.
    pub request: Request,
    /// The design.
    pub design: DesignName,
    /// `verify`'s one-line summary of the counterexample.
    pub summary: String,
    /// The flight.
    pub flight: CounterexampleFlight,
}

/// Finds the row's counterexample again and flies it; `Err` with a message when the row holds,
/// is unknown, or cannot be flown.
pub fn fly(
    scenario: &Scenario,
    params: &FlightParams,
    design: DesignName,
    request: Request,
) -> Result<Flown, String> {
    let row = format!(
        "{} ({}, {})",
        request.obligation,
        design.word(),
        request.formation
    );
    let found = closed_loop_counterexamples(scenario, &design, &request.formation, 0, None)
        .map_err(|e| e.to_string())?;
    let witness = match found.iter().find(|(n, _)| *n == request.obligation) {
        Some((_, Verdict::Violated(w))) => w,
        Some((_, Verdict::Holds)) => {
            return Err(format!("{row} holds: there is no counterexample to fly"));
        }
        Some((_, Verdict::Unknown(r))) => {
            return Err(format!(
                "{row} is unknown ({r}): there is no counterexample to fly"
            ));
        }
        None => return Err(format!("{row}: not a closed-loop obligation")),
    };
    let f = scenario
        .formations
        .iter()
        .find(|f| f.name == request.formation)
        .expect("checked by request");
    let desired: Vec<Point> = f.offsets.iter().map(|o| Point::new(o[0], o[1])).collect();
    let script = Script::of_witness(witness, Ending::of_obligation(request.obligation))
        .map_err(|e| e.to_string())?;
    let flown = FormationDesign::of(scenario, &design).map_err(|e| e.to_string())?;
    let flight = sim::counterexample::fly_script(params, &desired, &script, &flown)
        .map_err(|e| format!("the counterexample flight failed: {e}"))?;
    Ok(Flown {
        request,
        design,
        summary: witness.summary.clone(),
        flight,
    })
}

fn offset_text(o: Point) -> String {
    format!("({:.2}, {:.2})", o.x, o.y)
}

/// What the classification means, in one sentence.
fn meaning(f: &Flown) -> String {
    let cx = &f.flight;
    match (cx.classification, &cx.departure) {
        (Classification::Diverged, Some(d)) if d.index >= cx.steps.len() => format!(
            "after the trace the team, flying on under the design's local supervisors, reaches \
             the formation at t = {:.2} s, which the model says cannot happen",
            d.time
        ),
        (Classification::Diverged, Some(d)) => format!(
            "the flight leaves the trace at event {} ({}): {}",
            d.index + 1,
            d.expected,
            match &d.happened {
                Some(e) => format!("{e} happened instead at t = {:.2} s", d.time),
                None => format!("it did not happen by t = {:.1} s", d.time),
            }
        ),
        (Classification::Real, _) if cx.script.ending == Ending::Collision => format!(
            "the trace is reproduced and the UAVs come {:.2} m close, below d_safe = {} m",
            cx.min_separation.0, cx.flight.params.d_safe
        ),
        (Classification::Spurious, _) => format!(
            "the trace is reproduced but the UAVs stay {:.2} m or more apart (d_safe = {} m): \
             the collision is only between regions",
            cx.min_separation.0, cx.flight.params.d_safe
        ),
        _ if cx.script.loop_start.is_some() => format!(
            "the trace is reproduced, its cycle {LAPS} times: the team does in the air what the \
             lasso says"
        ),
        _ if cx.script.ending == Ending::Blocking => format!(
            "the trace is reproduced and the team, flying on under the design's local \
             supervisors, does not reach the formation in {BLOCKING_FLIGHT} s"
        ),
        _ => "the trace is reproduced: the team reaches, in the air, the state the model \
              finds bad"
            .to_string(),
    }
}

/// The text report.
pub fn text(f: &Flown, source: &str) -> Vec<String> {
    let cx = &f.flight;
    let mut lines = vec![
        format!(
            "simulate: counterexample of {} ({}, {}), scenario {source}",
            f.request.obligation,
            f.design.word(),
            f.request.formation
        ),
        format!("  verify: {}", f.summary),
        format!(
            "  initial regions {} / {}; placed at their points of closest approach: follower 1 \
             at {}, follower 2 at {} from their desired positions",
            cx.script.initial[0],
            cx.script.initial[1],
            offset_text(cx.start[0]),
            offset_text(cx.start[1])
        ),
    ];
    let width = cx.steps.iter().map(|s| s.event.len()).max().unwrap_or(0);
    for (i, s) in cx.steps.iter().enumerate() {
        let mark = match cx.script.loop_start {
            Some(l) if i == l => "  <- cycle starts here",
            _ => "",
        };
        let flown = match (s.time, s.separation) {
            (Some(t), Some(d)) => format!("flown at t = {t:.2} s, {d:.2} m apart"),
            _ => "not flown".to_string(),
        };
        lines.push(format!(
            "  {:>3}. {:<width$}  -> {}   {flown}{mark}",
            i + 1,
            s.event,
            s.regions
        ));
    }
    let (d, t) = cx.min_separation;
    let tail = if cx.script.ending == Ending::Collision && cx.departure.is_none() {
        format!(
            ", over the trace and while the team, flying on under the design's local \
             supervisors, stays in its last regions (at most {HOVER_AFTER} s)"
        )
    } else {
        String::new()
    };
    lines.push(format!(
        "  min separation: {d:.2} m at t = {t:.2} s (d_safe = {} m){tail}",
        cx.flight.params.d_safe
    ));
    for a in &cx.flight.anomalies {
        lines.push(format!("  anomaly: {a}"));
    }
    lines.push(format!(
        "  classification: {} ({})",
        cx.classification.word(),
        meaning(f)
    ));
    lines
}

/// The JSON object.
pub fn json(f: &Flown) -> Value {
    let cx = &f.flight;
    json!({
        "counterexample": {
            "obligation": f.request.obligation,
            "formation": f.request.formation,
            "design": f.design.word(),
            "summary": f.summary,
            "classification": cx.classification,
            "meaning": meaning(f),
            "min_separation": {"distance": cx.min_separation.0, "time": cx.min_separation.1, "d_safe": cx.flight.params.d_safe},
            "diverged_at": cx.departure,
            "initial_regions": cx.script.initial.iter().map(|r| r.to_string()).collect::<Vec<_>>(),
            "start": cx.start.iter().map(|o| [o.x, o.y]).collect::<Vec<_>>(),
            "loop_start": cx.script.loop_start,
            "events": cx.steps,
        }
    })
}

/// Notes a written file in both reports.
pub fn wrote(lines: &mut Vec<String>, json: &mut Value, path: &Path) {
    lines.push(format!("wrote {}", path.display()));
    if let Some(obj) = json.as_object_mut() {
        obj.entry("files")
            .or_insert_with(|| Value::Array(Vec::new()))
            .as_array_mut()
            .expect("an array")
            .push(Value::String(path.display().to_string()));
    }
}
