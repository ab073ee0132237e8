#!/usr/bin/env python3
"""Peer comparison of the checker (issue 4): runs our engine, SPIN's breadth-first search and
libFAUDES on the same models in one run, and prints states per second and the ratios.

Models:
  * the grid of agents (3 agents, 5 rings x 20 sectors x 2 layers: 7,880,400 states): ours through
    the generic Model interface; SPIN on grid.pml, generated here with the same moves;
  * the ten-machine transfer line (524,288 states): ours as a composition with its nonblocking
    verdict; SPIN on the checker's Promela export; libFAUDES Parallel + IsNonblocking on the same
    .gen files (Python `faudes` from <repo>/.venv or $AVIARY_FAUDES_PYTHON).

Our figures are medians of --repeat runs (default 3); SPIN and libFAUDES run once each (they take
tens of seconds). Usage: python3 benches/checker/compare.py [--repeat N] [--skip-faudes] [--skip-spin]
"""

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXPLORE = os.path.join(ROOT, "target", "release", "examples", "explore")


def ours(args, repeat):
    runs = []
    for _ in range(repeat):
        out = subprocess.run([EXPLORE] + args, check=True, capture_output=True, text=True).stdout
        runs.append(json.loads(out.strip().splitlines()[-1]))
    runs.sort(key=lambda r: r["seconds"])
    return runs[len(runs) // 2]


def grid_promela(agents=3, rings=5, sectors=20, layers=2):
    """The grid of agents in Promela: one d_step per agent and move, like families::Grid."""
    rs = rings * sectors
    lines = [f"/* {agents} agents on {rings} rings x {sectors} sectors x {layers} layers */"]
    for i in range(agents):
        lines.append(f"byte a{i} = {i};")
    lines.append("active proctype grid() {")
    lines.append("end:\n  do")
    for i in range(agents):
        x = f"a{i}"
        options = [
            ("1", f"{x} - {x} % {sectors} + ({x} % {sectors} + {sectors - 1}) % {sectors}"),
            ("1", f"{x} - {x} % {sectors} + ({x} % {sectors} + 1) % {sectors}"),
            (f"({x} / {sectors}) % {rings} > 0", f"{x} - {sectors}"),
            (f"({x} / {sectors}) % {rings} < {rings - 1}", f"{x} + {sectors}"),
        ]
        if layers > 1:
            options.append((f"{x} < {rs}", f"{x} + {rs}"))
            options.append((f"{x} >= {rs}", f"{x} - {rs}"))
        for guard, target in options:
            free = " && ".join(f"({target}) != a{j}" for j in range(agents) if j != i)
            lines.append(f"  :: d_step {{ {guard} && {free} -> {x} = {target} }}")
    lines.append("  od\n}")
    return "\n".join(lines) + "\n"


def spin(pml_text, workdir, label):
    os.makedirs(workdir, exist_ok=True)
    pml = os.path.join(workdir, "model.pml")
    with open(pml, "w") as f:
        f.write(pml_text)
    subprocess.run(["spin", "-a", "-o2", "model.pml"], cwd=workdir, check=True, capture_output=True)
    subprocess.run(["cc", "-O2", "-DBFS", "-DNOREDUCE", "-DMEMLIM=8192", "-o", "pan", "pan.c"],
                   cwd=workdir, check=True, capture_output=True)
    t0 = time.perf_counter()
    out = subprocess.run(["./pan", "-m10000000"], cwd=workdir, check=True, capture_output=True,
                         text=True).stdout
    wall = time.perf_counter() - t0
    states = int(re.search(r"(\d+) states, stored", out).group(1))
    m = re.search(r"pan: elapsed time ([\d.e+-]+) seconds", out)
    seconds = float(m.group(1)) if m else wall
    print(f"  SPIN BFS ({label}): {states} states stored in {seconds:.2f} s "
          f"({states / seconds / 1e6:.3f} M states/s)")
    return states, seconds


def faudes_python():
    cand = os.environ.get("AVIARY_FAUDES_PYTHON") or os.path.join(ROOT, ".venv", "bin", "python")
    return cand if os.path.exists(cand) else None


FAUDES_SCRIPT = r"""
import contextlib, io, json, sys, time
with contextlib.redirect_stdout(io.StringIO()):
    import faudes
faudes.StateNamesOff()
gens = []
for p in sys.argv[1:]:
    g = faudes.System()
    g.Read(p)
    gens.append(g)
t0 = time.perf_counter()
r = gens[0]
for g in gens[1:]:
    nxt = faudes.System()
    faudes.Parallel(r, g, nxt)
    r = nxt
t1 = time.perf_counter()
nb = bool(faudes.IsNonblocking(r))
t2 = time.perf_counter()
print(json.dumps({"states": r.Size(), "transitions": r.TransRelSize(), "nonblocking": nb,
                  "parallel": t1 - t0, "is_nonblocking": t2 - t1}))
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-faudes", action="store_true")
    ap.add_argument("--skip-spin", action="store_true")
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-p", "checker", "--example", "explore"],
                   cwd=ROOT, check=True)
    tmp = tempfile.mkdtemp(prefix="aviary-compare-")
    have_spin = shutil.which("spin") and shutil.which("cc") and not a.skip_spin

    print("grid of agents (3 agents, 5 x 20 x 2 slots)")
    g1 = ours(["grid", "1"], a.repeat)
    g2 = ours(["grid", "2"], a.repeat)
    for g in (g1, g2):
        print(f"  ours, {g['threads']} thread(s): {g['states']} states, {g['transitions']} "
              f"transitions in {g['seconds']:.3f} s ({g['states_per_second'] / 1e6:.2f} M states/s, "
              f"{g['bytes_per_state']:.2f} bytes/state, {g['visited_bytes']} visited bytes)")
    print(f"  2-thread speed-up: {g1['seconds'] / g2['seconds']:.2f}")
    if have_spin:
        states, sec = spin(grid_promela(), os.path.join(tmp, "grid"), "grid")
        assert states == g1["states"], f"SPIN stored {states}, ours {g1['states']}"
        print(f"  ratio ours(2 threads)/SPIN in states per second: "
              f"{g2['states_per_second'] / (states / sec):.1f}x")
    else:
        print("  SPIN skipped (spin or cc not installed, or --skip-spin)")

    print("transfer line of 10 machines and 9 buffers (exploration + nonblocking)")
    gen_dir = os.path.join(tmp, "line")
    pml = os.path.join(tmp, "line.pml")
    l1 = ours(["line", "10", "1", "--gen", gen_dir, "--promela", pml], a.repeat)
    l2 = ours(["line", "10", "2"], a.repeat)
    for l in (l1, l2):
        print(f"  ours, {l['threads']} thread(s): {l['states']} states, {l['transitions']} "
              f"transitions, nonblocking {l['nonblocking']}, {l['seconds']:.3f} s")
    if have_spin:
        with open(pml) as f:
            states, sec = spin(f.read(), os.path.join(tmp, "line-spin"), "transfer line")
        assert states == l1["states"], f"SPIN stored {states}, ours {l1['states']}"
        print(f"  ratio SPIN/ours(2 threads) in seconds: {sec / l2['seconds']:.1f}x")
    py = faudes_python()
    if py and not a.skip_faudes:
        files = sorted(os.path.join(gen_dir, f) for f in os.listdir(gen_dir))
        # Machines then buffers, as the checker composes them.
        files.sort(key=lambda p: (os.path.basename(p)[0] != "M", int(os.path.basename(p)[1:-4])))
        out = subprocess.run([py, "-c", FAUDES_SCRIPT] + files, check=True, capture_output=True,
                             text=True).stdout
        fr = json.loads(out.strip().splitlines()[-1])
        total = fr["parallel"] + fr["is_nonblocking"]
        print(f"  libFAUDES: {fr['states']} states, {fr['transitions']} transitions, nonblocking "
              f"{fr['nonblocking']}: Parallel {fr['parallel']:.2f} s + IsNonblocking "
              f"{fr['is_nonblocking']:.2f} s = {total:.2f} s")
        assert fr["states"] == l1["states"] and fr["transitions"] == l1["transitions"]
        print(f"  ratio libFAUDES/ours(2 threads) in seconds: {total / l2['seconds']:.0f}x")
    else:
        print("  libFAUDES skipped (no Python with faudes, or --skip-faudes)")
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
