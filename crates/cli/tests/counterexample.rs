//! End-to-end tests of `simulate --counterexample`: the paper design's collision
//! counterexamples of both formations flown and classified (phase 1 real: text snapshot;
//! phase 2 spurious: JSON fields), the
//! structure of the three plots (insta snapshots of what they draw), the animated SVG rendered
//! by headless Chromium (a screenshot that is not blank, and two moments of the animation that
//! differ), and bad input (exit 2, one line).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{scratch, simulate};
use std::sync::OnceLock;

/// The phase-1 collision counterexample of the paper's design, flown once: its printed report
/// and output directory.
fn phase1() -> &'static (String, PathBuf) {
    static RUN: OnceLock<(String, PathBuf)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = scratch("cx-phase1");
        let out = simulate(&[
            "--design",
            "paper",
            "--counterexample",
            "collision-free:phase1",
            "--out",
            dir.to_str().unwrap(),
        ]);
        let text = String::from_utf8_lossy(&out.stdout).replace(&dir.display().to_string(), "OUT");
        assert_eq!(
            out.status.code(),
            Some(0),
            "{text}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (text, dir)
    })
}

#[test]
fn the_phase1_collision_is_flown_event_by_event_and_is_real() {
    let (text, _) = phase1();
    assert!(text.contains("classification: real"), "{text}");
    insta::assert_snapshot!("collision_phase1", text);
}

#[test]
fn the_phase2_collision_is_spurious_in_json() {
    let dir = scratch("cx-phase2");
    let out = simulate(&[
        "--design",
        "paper",
        "--counterexample",
        "collision-free:phase2",
        "--json",
        "--no-files",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let cx = &v["counterexample"];
    assert_eq!(cx["obligation"], "collision-free");
    assert_eq!(cx["formation"], "phase2");
    assert_eq!(cx["design"], "paper");
    assert_eq!(cx["classification"], "spurious");
    assert!(cx["diverged_at"].is_null());
    let d = cx["min_separation"]["distance"].as_f64().unwrap();
    assert!((d - 4.76).abs() < 0.005, "{d}");
    let events: Vec<&str> = cx["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["event"].as_str().unwrap())
        .collect();
    assert_eq!(events, ["Ca_12F", "Stop_2", "Ct+_1", "d_1(9,3)"]);
    assert!(cx["events"][3]["time"].as_f64().unwrap() > 0.0);
    assert!(!dir.join("cx-xy.svg").exists(), "--no-files writes nothing");
}

/// What an SVG draws, one line per kind of element, for snapshots: how many polygons (shaded
/// regions), polylines (series and grid), circles and animations, and every text label.
fn structure(svg: &str) -> String {
    let count = |tag: &str| svg.matches(tag).count();
    let mut out = vec![
        format!("polygons: {}", count("<polygon")),
        format!("polylines: {}", count("<polyline")),
        format!("circles: {}", count("<circle")),
        format!("animations: {}", count("<animate ")),
        format!("follower dots: {}", count("class=\"follower")),
        format!("d_safe circles: {}", count("class=\"d_safe\"")),
    ];
    let mut rest = svg;
    while let Some(i) = rest.find("<text") {
        let after = &rest[i..];
        let start = after.find('>').map_or(0, |j| j + 1);
        let end = after.find("</text>").unwrap_or(start);
        let label = after[start..end].trim();
        // Axis tick numbers depend on the zoom only; the labels that say what is drawn stay.
        if label.parse::<f64>().is_err() {
            out.push(format!("text: {label}"));
        }
        rest = &after[end.max(1)..];
    }
    out.join("\n")
}

#[test]
fn the_plots_draw_the_regions_the_series_and_the_thresholds() {
    let (_, dir) = phase1();
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
    let xy = read("cx-xy.svg");
    // Follower 1's two regions and follower 2's one, shaded, and the leader's triangle.
    assert_eq!(xy.matches("<polygon").count(), 4);
    insta::assert_snapshot!("cx_xy_structure", structure(&xy));
    let separation = read("cx-separation.svg");
    assert!(separation.contains("d_safe = 3 m") && separation.contains("d_alarm = 15 m"));
    insta::assert_snapshot!("cx_separation_structure", structure(&separation));
    let animated = read("cx-flight.svg");
    assert_eq!(animated.matches("<animate ").count(), 6);
    insta::assert_snapshot!("cx_flight_structure", structure(&animated));
}

/// Headless Chromium, when installed (`.ci/run` installs Debian's `chromium` and sets
/// `AVIARY_REQUIRE_CHROMIUM`, so there a missing browser fails instead of skipping).
fn chromium() -> Option<PathBuf> {
    let found = ["chromium", "chromium-browser"].iter().find_map(|name| {
        std::env::var_os("PATH").and_then(|paths| {
            std::env::split_paths(&paths)
                .map(|p| p.join(name))
                .find(|p| p.is_file())
        })
    });
    if found.is_none() {
        assert!(
            std::env::var_os("AVIARY_REQUIRE_CHROMIUM").is_none(),
            "AVIARY_REQUIRE_CHROMIUM is set but no chromium is on PATH"
        );
    }
    found
}

/// A screenshot of `svg` after `millis` ms of virtual time, decoded to RGBA pixels.
fn screenshot(browser: &Path, svg: &Path, millis: u32, dir: &Path) -> Vec<u8> {
    let png = dir.join(format!("shot-{millis}.png"));
    let profile = dir.join(format!("profile-{millis}"));
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--window-size=640,640",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--virtual-time-budget={millis}"))
        .arg(format!("--screenshot={}", png.display()))
        .arg(format!("file://{}", svg.display()))
        .output()
        .expect("chromium runs");
    assert!(
        png.is_file(),
        "no screenshot: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let channels = info.color_type.samples();
    // RGB(A) as RGBA, so that both screenshots compare pixel by pixel.
    buf.chunks(channels)
        .flat_map(|p| [p[0], p[1 % channels], p[2 % channels], 255])
        .collect()
}

#[test]
fn the_animation_plays_in_a_browser() {
    let Some(browser) = chromium() else {
        println!("browser test skipped: chromium is not installed (apt-get install chromium)");
        return;
    };
    let (_, dir) = phase1();
    let shots = scratch("cx-browser");
    let svg = dir.join("cx-flight.svg");
    let early = screenshot(&browser, &svg, 100, &shots);
    let late = screenshot(&browser, &svg, 4000, &shots);
    let pixels = early.len() / 4;
    let inked = early
        .chunks(4)
        .filter(|p| p[..3].iter().any(|&c| c < 200))
        .count();
    assert!(
        inked * 100 > pixels,
        "the screenshot is blank: {inked} of {pixels} pixels drawn"
    );
    assert_eq!(early.len(), late.len());
    let moved = early
        .chunks(4)
        .zip(late.chunks(4))
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        moved > 50,
        "the animation shows the same frame at 0.1 s and 4 s ({moved} pixels differ)"
    );
}

#[test]
fn bad_requests_exit_2_with_one_line() {
    for (args, needle) in [
        (
            vec!["--design", "paper", "--counterexample", "bogus"],
            "unknown obligation 'bogus'",
        ),
        (
            vec!["--design", "paper", "--counterexample", "decomposable"],
            "has no flight",
        ),
        (
            vec![
                "--design",
                "paper",
                "--counterexample",
                "collision-free:phase9",
            ],
            "no formation 'phase9'",
        ),
        (
            vec![
                "--design",
                "corrected",
                "--counterexample",
                "collision-free",
            ],
            "collision-free (corrected, phase1) holds",
        ),
    ] {
        let out = simulate(&[args.as_slice(), &["--no-files"]].concat());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}: no partial output");
    }
}
