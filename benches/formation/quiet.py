#!/usr/bin/env python3
"""Criterion medians of one benchmark row, each round between two readings of a fixed reference.

Each round also runs, by default, the 1-thread row beside the 2-thread one, so that the rounds
the machine ran at its quiet speed can be told from the others, speed-ups included.

Why: on this shared 2-core VM the speed of the same binary swings by a factor of two within
minutes (other tenants share the last-level cache), so a single criterion median says little
about the machine's quiet speed, which is what issue 10's targets are stated for. The reference
is the engine's grid of agents (`examples/explore grid 2`, 7,880,400 states: the issue's other
2-thread target), read before and after every round as the median of three runs. A round counts
as quiet when both readings are within `--slack` of the fastest reading of the whole campaign;
the summary gives the row's medians over the quiet rounds and over all rounds, side by side.

    python3 benches/formation/quiet.py [--rounds 20] [--slack 0.10] [--bench closed_loop_paper_phase1_t2]

Run from the repository root with nothing else running. It builds what it runs first (release
profile, the criterion bench of `crates/formation/benches/obligations.rs` and the `explore`
example of the checker) and writes nothing but its criterion data under a temporary directory.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile


def bench_executable(package, bench):
    """Builds the criterion bench `bench` of `package` and returns its executable's path."""
    out = subprocess.run(
        ["cargo", "bench", "-p", package, "--bench", bench, "--no-run", "--message-format=json"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    for line in out.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg.get("executable") and \
                msg["target"]["name"] == bench:
            return msg["executable"]
    sys.exit(f"quiet.py: cargo built no executable for bench {bench} of {package}")


def reference(explore):
    """The grid's states per second on 2 threads, median of three runs (M states/s)."""
    rates = []
    for _ in range(3):
        out = subprocess.run([explore, "grid", "2"], check=True, capture_output=True, text=True)
        rates.append(json.loads(out.stdout)["states_per_second"] / 1e6)
    return statistics.median(rates)


def row(executable, bench, home):
    """One criterion run of `obligations/<bench>`: its median in milliseconds."""
    env = dict(os.environ, CRITERION_HOME=home)
    subprocess.run(
        [executable, "--bench", f"^obligations/{bench}$"],
        check=True,
        capture_output=True,
        cwd="crates/formation",
        env=env,
    )
    with open(os.path.join(home, "obligations", bench, "new", "estimates.json")) as f:
        return json.load(f)["median"]["point_estimate"] / 1e6


def summary(label, values):
    if not values:
        return f"{label}: none"
    return (f"{label}: {len(values)} rounds, least {min(values):.1f}, median "
            f"{statistics.median(values):.1f}, most {max(values):.1f} ms")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--rounds", type=int, default=20)
    p.add_argument("--slack", type=float, default=0.10)
    p.add_argument("--bench", default="closed_loop_paper_phase1_t2")
    p.add_argument("--also", default="closed_loop_paper_phase1_t1",
                   help="a second row run in each round (default the 1-thread one: the "
                        "round's speed-up is its median over the first row's); '' for none")
    p.add_argument("--target", type=float, default=102.0,
                   help="the row's target in ms, reported against (default 102: 5 M states/s)")
    a = p.parse_args()
    subprocess.run(["cargo", "build", "--release", "-p", "checker", "--example", "explore"],
                   check=True, capture_output=True)
    explore = os.path.join("target", "release", "examples", "explore")
    executable = bench_executable("formation", "obligations")
    rounds = []  # (grid before, row ms, second row ms or None, grid after)
    with tempfile.TemporaryDirectory() as home:
        for r in range(a.rounds):
            before = reference(explore)
            ms = row(executable, a.bench, home)
            also = row(executable, a.also, home) if a.also else None
            after = reference(explore)
            rounds.append((before, ms, also, after))
            extra = f", {a.also} {also:6.1f} ms (speed-up {also / ms:.2f})" if also else ""
            print(f"round {r + 1:2}: grid {before:5.1f} M/s, {a.bench} {ms:6.1f} ms{extra}, "
                  f"grid {after:5.1f} M/s", flush=True)
    best = max(max(r[0], r[3]) for r in rounds)
    floor = (1 - a.slack) * best
    quiet_rounds = [r for r in rounds if r[0] >= floor and r[3] >= floor]
    quiet = [r[1] for r in quiet_rounds]
    every = [r[1] for r in rounds]
    print(f"fastest grid reading {best:.1f} M states/s; quiet: both readings at least "
          f"{floor:.1f}")
    print(summary("quiet", quiet))
    print(summary("all", every))
    if a.also:
        quiet_up = [r[2] / r[1] for r in quiet_rounds]
        every_up = [r[2] / r[1] for r in rounds]
        if quiet_up:
            print(f"speed-up ({a.also} over {a.bench}): quiet median "
                  f"{statistics.median(quiet_up):.2f}, all median {statistics.median(every_up):.2f}")
    if quiet:
        verdict = "meets" if statistics.median(quiet) <= a.target else "misses"
        print(f"quiet median {statistics.median(quiet):.1f} ms {verdict} the target of "
              f"{a.target:.0f} ms")


if __name__ == "__main__":
    main()
