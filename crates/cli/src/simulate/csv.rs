//! `trace.csv`: one row per sample (every RK4 step and every event instant) with the leader's
//! and followers' positions, the followers' regions and controllers, the separation, and the
//! discrete events that happened at that instant (space-separated, in order).

use std::fmt::Write;

use sim::flight::Flight;

/// The CSV text of a flight.
pub fn trace(flight: &Flight) -> String {
    let mut out = String::from(
        "time,phase,leader_x,leader_y,f1_x,f1_y,f1_ring,f1_sector,f1_law,\
         f2_x,f2_y,f2_ring,f2_sector,f2_law,separation,events\n",
    );
    let mut next_event = 0;
    for s in &flight.samples {
        let mut events = Vec::new();
        while let Some(e) = flight.events.get(next_event) {
            if e.time > s.time || e.phase > s.phase {
                break;
            }
            events.push(e.event.name());
            next_event += 1;
        }
        let _ = write!(
            out,
            "{:.4},{},{:.4},{:.4}",
            s.time,
            s.phase + 1,
            s.leader.x,
            s.leader.y
        );
        for k in 0..2 {
            let _ = write!(
                out,
                ",{:.4},{:.4},{},{},{}",
                s.followers[k].x,
                s.followers[k].y,
                s.regions[k].ring,
                s.regions[k].sector,
                s.laws[k]
            );
        }
        let _ = writeln!(out, ",{:.4},{}", s.separation, events.join(" "));
    }
    out
}
