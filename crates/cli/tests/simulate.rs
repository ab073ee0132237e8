//! End-to-end tests of the `simulate` binary: the paper's scenario (summary snapshot, exit code,
//! files), and bad input (exit code 2, one line naming the file).

mod common;

use std::path::Path;
use std::process::Output;

use common::{scratch, simulate};

/// The summary with the output directory replaced, so the snapshot does not depend on it.
fn stdout_of(out: &Output, dir: &Path) -> String {
    String::from_utf8_lossy(&out.stdout).replace(&dir.display().to_string(), "OUT")
}

#[test]
fn the_paper_scenario_flies_consistently() {
    let dir = scratch("simulate-paper");
    let out = simulate(&["--out", dir.to_str().unwrap()]);
    let text = stdout_of(&out, &dir);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("trace: consistent"), "{text}");
    insta::assert_snapshot!("paper_summary", text);
    // The files exist and hold real content.
    let csv = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let rows = csv.lines().count();
    assert!(rows > 2000, "{rows} rows");
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .starts_with("time,phase,leader_x")
    );
    assert!(
        csv.contains("Ca_12") || csv.contains("Ca_21"),
        "an alarm in the trace"
    );
    for (name, min_kb) in [("xy.svg", 40), ("regions.svg", 20), ("separation.svg", 10)] {
        let svg = std::fs::read_to_string(dir.join(name)).unwrap();
        assert!(svg.starts_with("<svg"), "{name}");
        assert!(svg.trim_end().ends_with("</svg>"), "{name}");
        assert!(svg.len() > min_kb * 1000, "{name}: {} bytes", svg.len());
        assert!(svg.matches("<polyline").count() > 5, "{name}: lines drawn");
    }
}

#[test]
fn the_paper_design_stops_and_releases_then_circles_after_the_switch() {
    let out = simulate(&["--design", "paper", "--no-files"]);
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    // The second formation is not reached: follower 2 circles with follower 1 held (exit 1).
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains("follower 1 stopped follower 2 (Stop_2)"),
        "{text}"
    );
    assert!(
        text.contains("follower 2 stopped follower 1 (Stop_1)"),
        "{text}"
    );
    assert!(text.contains("follower 1 does not reach ring 1"), "{text}");
    insta::assert_snapshot!("paper_design_summary", text);
}

#[test]
fn json_output_is_one_object() {
    let out = simulate(&["--no-files", "--json"]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["result"], true);
    assert_eq!(v["trace"]["verdict"], "holds");
    assert_eq!(v["vertex_conditions"]["verdict"], "holds");
    assert_eq!(v["phases"].as_array().unwrap().len(), 2);
    assert!(v["min_separation"]["distance"].as_f64().unwrap() > 3.0);
}

#[test]
fn bad_input_exits_2_naming_the_file() {
    let dir = scratch("simulate-bad");
    let missing = dir.join("missing.toml");
    let out = simulate(&[missing.to_str().unwrap(), "--no-files"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("missing.toml") && err.lines().count() == 1,
        "{err}"
    );

    let paper = formation::scenario::PAPER_TOML;
    let cases = [
        (
            "bad-sim.toml",
            format!("{paper}\n[simulation]\nstep = \"x\"\n"),
            "invalid type",
        ),
        (
            "unknown.toml",
            format!("{paper}\n[simulation]\nbogus = 1\n"),
            "bogus",
        ),
        (
            "eta.toml",
            format!("{paper}\n[simulation]\neta = 2.0\n"),
            "eta",
        ),
        (
            "step.toml",
            format!("{paper}\n[simulation]\nstep = 0.0\n"),
            "step",
        ),
        (
            "toml.toml",
            paper.replacen("\nn_r = 11\n", "\nn_r = \n", 1),
            "expected",
        ),
    ];
    for (name, text, needle) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let out_dir = dir.join(format!("{name}-out"));
        let out = simulate(&[path.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(name) && err.contains(needle), "{name}: {err}");
        if ["bad-sim.toml", "toml.toml"].contains(&name) {
            // Syntax and type errors carry their line: `FILE:LINE: message`.
            let after = err.split(&format!("{name}:")).nth(1).unwrap_or("");
            assert!(
                after.starts_with(|c: char| c.is_ascii_digit()),
                "{name}: {err}"
            );
        }
        assert_eq!(err.lines().count(), 1, "{name}: {err}");
        assert!(!out_dir.exists(), "{name}: no output on bad input");
    }
}

#[test]
fn a_bad_gain_is_refused_before_flight() {
    let dir = scratch("simulate-gain");
    let path = dir.join("gain.toml");
    let text = format!(
        "{}\n[simulation]\ngains = {{ exit_speed = 1.2, centre_speed = 1.2, hover_gain = 0.2 }}\n",
        formation::scenario::PAPER_TOML
    );
    std::fs::write(&path, text).unwrap();
    let out = simulate(&[path.to_str().unwrap(), "--no-files"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains("vertex conditions: violated")
            && text.contains("region (1,1), controller Cr+"),
        "{text}"
    );
}
