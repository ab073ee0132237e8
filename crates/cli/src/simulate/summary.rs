//! The printed summary of a flight (text or one JSON object): parameters, the vertex-condition
//! check, per formation the reach times, every alarm with its time, who stopped and released
//! whom, the minimum separation and the trace verdict. Times are rounded to 0.1 s and distances
//! to 0.01 m, so the text is stable enough to snapshot.

use std::path::Path;

use serde_json::{Value, json};
use sim::Event;
use sim::flight::{Flight, FlightParams, Switch};
use sim::scenario::Reference;
use sim::trace::TraceVerdict;
use sim::vertex::VertexReport;

use super::Loaded;
use formation::design::DesignName;

/// The summary being assembled.
pub struct Summary {
    lines: Vec<String>,
    json: Value,
    ok: bool,
    reference: Option<Reference>,
    formations: Vec<String>,
}

fn reach_text(t: Option<f64>) -> String {
    match t {
        Some(0.0) => "starts in ring 1".into(),
        Some(t) => format!("reaches ring 1 after {t:.1} s"),
        None => "does not reach ring 1".into(),
    }
}

/// Where a formation switch found the followers (offsets from the new desired positions) and,
/// for a formation with stated initial offsets, how long they flew there.
fn switch_text(w: &Switch) -> String {
    let at: Vec<String> = w
        .offsets
        .iter()
        .enumerate()
        .map(|(k, o)| {
            format!(
                "follower {} at ({:.2}, {:.2}), {:.2} m from its new place",
                k + 1,
                o.x,
                o.y,
                o.norm()
            )
        })
        .collect();
    let mut line = format!(
        "  the switch at t = {:.1} s found {}",
        w.time,
        at.join(", ")
    );
    if let Some(t) = w.transit {
        line += &format!(
            "; they flew {t:.1} s to the formation's stated initial offsets (within {} m)",
            sim::flight::TRANSIT_TOLERANCE
        );
    }
    line
}

impl Summary {
    /// The header: scenario, design, parameters and the vertex-condition check.
    pub fn new(
        loaded: &Loaded,
        design: DesignName,
        params: &FlightParams,
        vertex: &VertexReport,
    ) -> Self {
        let p = &params.partition;
        let mut lines = vec![format!(
            "simulate: scenario '{}' ({}), design '{}'",
            loaded.scenario.name,
            loaded.source,
            design.word()
        )];
        lines.push(format!(
            "  R_m = {} m, n_r = {}, n_theta = {}, u_max = {} m/s, d_safe = {} m, d_alarm = {} m, \
             RK4 step {} s, leader velocity ({}, {}) m/s",
            p.r_max(),
            p.n_r(),
            p.n_theta(),
            params.u_max,
            params.d_safe,
            params.d_alarm,
            params.step,
            params.leader.velocity.x,
            params.leader.velocity.y
        ));
        let v = match &vertex.verdict {
            des::Verdict::Holds => format!(
                "vertex conditions: holds ({} regions, {} controllers, {} conditions; every exit \
                 within {:.1} s)",
                vertex.regions, vertex.laws, vertex.conditions, vertex.max_exit_time
            ),
            des::Verdict::Violated(w) => format!(
                "vertex conditions: violated ({} of {} controllers fail; first: {w}); not flown",
                vertex.failed_laws, vertex.laws
            ),
            des::Verdict::Unknown(r) => format!("vertex conditions: unknown ({r}); not flown"),
        };
        lines.push(v);
        let json = json!({
            "scenario": loaded.scenario.name,
            "design": design.word(),
            "vertex_conditions": {
                "verdict": vertex.verdict.word(),
                "witness": vertex.verdict.witness().map(|w| json!({
                    "region": w.region.to_string(),
                    "controller": w.controller.label(),
                    "vertex": w.vertex,
                    "condition": w.condition,
                })),
                "regions": vertex.regions,
                "controllers": vertex.laws,
                "conditions": vertex.conditions,
            },
        });
        Self {
            lines,
            json,
            ok: vertex.verdict.holds(),
            reference: loaded.spec.reference.clone(),
            formations: loaded
                .scenario
                .formations
                .iter()
                .map(|f| f.name.clone())
                .collect(),
        }
    }

    /// The flight's results.
    pub fn flight(&mut self, flight: &Flight, verdict: &TraceVerdict) {
        let reference = self.reference.clone();
        let names: Vec<String> = (0..flight.phases.len())
            .map(|p| match self.formations.get(p) {
                Some(n) => format!("formation {} '{n}'", p + 1),
                None => format!("formation {}", p + 1),
            })
            .collect();
        let mut phases_json = Vec::new();
        for (p, s) in flight.phases.iter().enumerate() {
            self.lines.push(format!(
                "{} from t = {:.1} s: follower 1 starts in {}, follower 2 in {}",
                names[p], s.start, s.initial_regions[0], s.initial_regions[1]
            ));
            if let Some(w) = &s.switch {
                self.lines.push(switch_text(w));
            }
            let mut reach_json = Vec::new();
            for k in 0..2 {
                let mut line = format!("  follower {} {}", k + 1, reach_text(s.reach[k]));
                if let Some(r) = reference.as_ref().and_then(|r| r.reach.get(p)?.get(k)) {
                    line += &format!(" (paper: {r} s)");
                }
                self.lines.push(line);
                reach_json.push(s.reach[k]);
            }
            let mut alarms_json = Vec::new();
            let mut alarm_count = 0;
            for e in flight.events.iter().filter(|e| e.phase == p) {
                let t = e.time;
                match e.event {
                    Event::Alarm { k, l, front } => {
                        let mut line = format!(
                            "  t = {t:.1} s: alarm {}: follower {l} entered follower {k}'s alarm \
                             zone ({}), real distance {:.2} m",
                            e.event,
                            if front { "in front" } else { "not in front" },
                            e.separation
                        );
                        if let Some(r) = reference
                            .as_ref()
                            .and_then(|r| r.alarm.get(p)?.get(alarm_count))
                        {
                            line += &format!(" (paper: {r} s)");
                        }
                        alarm_count += 1;
                        self.lines.push(line);
                        alarms_json.push(json!({
                            "time": t, "event": e.event.name(), "separation": e.separation,
                        }));
                    }
                    Event::Clear { .. } => self.lines.push(format!(
                        "  t = {t:.1} s: {} (the pair left the alarm pairs), real distance {:.2} m",
                        e.event, e.separation
                    )),
                    Event::Stop { k } => self.lines.push(format!(
                        "  t = {t:.1} s: follower {} stopped follower {k} ({})",
                        e.issuer, e.event
                    )),
                    Event::Release { k, l } => self.lines.push(format!(
                        "  t = {t:.1} s: follower {k} released follower {l} ({})",
                        e.event
                    )),
                    _ => {}
                }
            }
            phases_json.push(json!({
                "start": s.start,
                "initial_regions": s.initial_regions.iter().map(|r| r.to_string()).collect::<Vec<_>>(),
                "reach": reach_json,
                "switch": s.switch.as_ref().map(|w| json!({
                    "time": w.time,
                    "offsets": w.offsets.iter().map(|o| [o.x, o.y]).collect::<Vec<_>>(),
                    "transit": w.transit,
                })),
                "alarms": alarms_json,
            }));
        }
        let (dmin, tmin) = flight.min_separation;
        let d_safe = flight.params.d_safe;
        self.lines.push(format!(
            "min separation: {dmin:.2} m at t = {tmin:.1} s (d_safe = {d_safe} m)"
        ));
        for a in &flight.anomalies {
            self.lines.push(format!("anomaly: {a}"));
        }
        let events = flight.events.len();
        self.lines.push(match verdict {
            TraceVerdict::Consistent { events } => {
                format!("trace: consistent ({events} events replayed on the verified closed loop)")
            }
            other => format!("trace: {other}"),
        });
        let reached = flight
            .phases
            .iter()
            .all(|s| s.reach.iter().all(Option::is_some));
        self.ok &=
            verdict.is_consistent() && dmin > d_safe && flight.anomalies.is_empty() && reached;
        let obj = self.json.as_object_mut().expect("an object");
        obj.insert("phases".into(), Value::Array(phases_json));
        obj.insert(
            "min_separation".into(),
            json!({"distance": dmin, "time": tmin, "d_safe": d_safe}),
        );
        obj.insert(
            "anomalies".into(),
            Value::Array(
                flight
                    .anomalies
                    .iter()
                    .map(|a| Value::String(a.to_string()))
                    .collect(),
            ),
        );
        obj.insert(
            "trace".into(),
            match verdict {
                TraceVerdict::Consistent { events } => {
                    json!({"verdict": "holds", "result": true, "events": events})
                }
                TraceVerdict::Inconsistent(d) => json!({
                    "verdict": "violated", "result": false, "events": events,
                    "witness": d, "reason": d.to_string(),
                }),
                TraceVerdict::Unknown { reason } => {
                    json!({"verdict": "unknown", "result": false, "reason": reason})
                }
            },
        );
        obj.insert("events".into(), json!(events));
    }

    /// Notes a written file.
    pub fn wrote(&mut self, path: &Path) {
        self.lines.push(format!("wrote {}", path.display()));
        if let Some(obj) = self.json.as_object_mut() {
            obj.entry("files")
                .or_insert_with(|| Value::Array(Vec::new()))
                .as_array_mut()
                .expect("an array")
                .push(Value::String(path.display().to_string()));
        }
    }

    /// Whether every expectation was met.
    pub fn ok(&self) -> bool {
        self.ok
    }

    /// Prints the summary.
    pub fn print(&mut self, json: bool) {
        if json {
            if let Some(obj) = self.json.as_object_mut() {
                obj.insert("result".into(), Value::Bool(self.ok));
            }
            println!("{}", self.json);
        } else {
            for l in &self.lines {
                println!("{l}");
            }
        }
    }
}
