#!/usr/bin/env python3
"""The transfer line, ours against libFAUDES, on the same files in one run (issue 2, DESIGN.md
section 9).

Writes the transfer line's .gen files (ten machines `I -s_i-> W -f_i-> I`, `s_i` controllable, and
nine one-slot buffers `E -f_i-> F -s_{i+1}-> E`) to benches/out/transfer_line/, then times on
those files
  * ours: the release build of `crates/oracle/examples/sync_nonblocking.rs` (`des::compose::sync`
    of the 19 files, then `des::nonblocking::is_nonblocking`);
  * libFAUDES: `Parallel` of the 19 files left to right, then `IsNonblocking`, with
    `StateNamesOff()`;
checks that both find the same state and transition counts and the same verdict, and prints the
medians and the ratio (also written to benches/out/compare_faudes.json).

It also times the file round trip (issue 13) with the release `des` binary: `des sync` of the 19
files to a .gen file (named states `I|W|E|...`, 248 MB), then `des nonblocking` of that file,
each a separate process, start to end; and the same with `--anonymous` (numbered states).
Its ratio is libFAUDES's `Parallel` + `IsNonblocking` (median, same run) over the round trip's
median; the target is at least 10. The CPU ratio (user + system seconds, libFAUDES's process
time over the two `des` processes') is also printed: on a machine that other work shares, it is
the steadier of the two.

Run it with the oracle's Python: `cargo xtask bench-compare [--repeat N] [--faudes-repeat M]`
(or `.venv/bin/python benches/compare_faudes.py` after `cargo xtask oracle-setup`).
"""

import argparse
import contextlib
import io
import json
import os
import pathlib
import resource
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def gen_text(name, alphabet, transitions, init, marked):
    """A System .gen file: alphabet as (event, controllable) pairs, named states."""
    states = []
    for x1, _, x2 in transitions:
        for q in (x1, x2):
            if q not in states:
                states.append(q)
    flags = " ".join(e + (" +C+" if c else "") for e, c in alphabet)
    rel = "\n".join("%s %s %s" % t for t in transitions)
    return (
        '<Generator name="%s" ftype="System">\n<Alphabet>\n%s\n</Alphabet>\n'
        "<States>\n%s\n</States>\n<TransRel>\n%s\n</TransRel>\n"
        "<InitStates>\n%s\n</InitStates>\n<MarkedStates>\n%s\n</MarkedStates>\n"
        "</Generator>\n" % (name, flags, " ".join(states), rel, init, marked)
    )


def write_transfer_line(directory, machines):
    directory.mkdir(parents=True, exist_ok=True)
    for old in directory.glob("*.gen"):
        old.unlink()
    files = []
    for i in range(1, machines + 1):
        s, f = "s%d" % i, "f%d" % i
        files.append(("M%d" % i, gen_text("M%d" % i, [(s, True), (f, False)],
                                          [("I", s, "W"), ("W", f, "I")], "I", "I")))
        if i < machines:
            nxt = "s%d" % (i + 1)
            files.append(("B%d" % i, gen_text("B%d" % i, [(f, False), (nxt, True)],
                                              [("E", f, "F"), ("F", nxt, "E")], "E", "E")))
    paths = []
    for name, text in files:
        p = directory / ("%s.gen" % name)
        p.write_text(text)
        paths.append(p)
    return paths


def build(what, path):
    """Builds a release binary (cargo arguments `what`) and returns its path under target/."""
    cargo = os.environ.get("CARGO", "cargo")
    cmd = [cargo, "build", "--release", "--quiet"] + what
    print("building ours: %s" % " ".join(cmd), flush=True)
    subprocess.run(cmd, cwd=ROOT, check=True)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    if not target.is_absolute():
        target = ROOT / target
    return target / "release" / path


def build_ours():
    return build(["-p", "oracle", "--example", "sync_nonblocking"],
                 pathlib.Path("examples") / "sync_nonblocking")


def run_round_trip(des, paths, directory, repeat, anonymous):
    """Seconds of `des sync PATHS -o line.gen` then `des nonblocking line.gen` (two processes),
    per repetition, with the file's size and the verdict."""
    out = directory / ("line-anonymous.gen" if anonymous else "line.gen")
    flag = ["--anonymous"] if anonymous else []
    seconds, sync_s, read_s, cpu = [], [], [], []
    verdict = None
    for _ in range(repeat):
        c0 = children_cpu()
        t0 = time.perf_counter()
        subprocess.run([str(des)] + flag + ["sync"] + [str(p) for p in paths] + ["-o", str(out)],
                       check=True, capture_output=True)
        t1 = time.perf_counter()
        r = subprocess.run([str(des), "nonblocking", str(out)], check=True, capture_output=True,
                           text=True)
        t2 = time.perf_counter()
        verdict = r.stdout.split("\n")[0] == "true"
        cpu.append(children_cpu() - c0)
        seconds.append(t2 - t0)
        sync_s.append(t1 - t0)
        read_s.append(t2 - t1)
        print("  round trip%s: %.2f s (sync + write %.2f s, read + nonblocking %.2f s)"
              % (" --anonymous" if anonymous else "", t2 - t0, t1 - t0, t2 - t1), flush=True)
    return {"seconds": seconds, "sync_seconds": sync_s, "nonblocking_seconds": read_s,
            "cpu_seconds": cpu, "bytes": out.stat().st_size, "nonblocking": verdict}


def children_cpu():
    """User + system CPU seconds of the finished child processes (a fair measure when other
    work shares the cores)."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_ours(binary, paths, repeat):
    out = subprocess.run([str(binary), "--repeat", str(repeat)] + [str(p) for p in paths],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def run_faudes(paths, repeat):
    with contextlib.redirect_stdout(io.StringIO()):
        import faudes
    faudes.StateNamesOff()
    gens = []
    for p in paths:
        g = faudes.System()
        g.Read(str(p))
        gens.append(g)
    par, nb, total, cpu = [], [], [], []
    result = None
    for _ in range(repeat):
        c0 = time.process_time()
        t0 = time.perf_counter()
        r = faudes.Generator(gens[0])
        for g in gens[1:]:
            out = faudes.Generator()
            faudes.Parallel(r, g, out)
            r = out
        t1 = time.perf_counter()
        nonblocking = bool(faudes.IsNonblocking(r))
        t2 = time.perf_counter()
        cpu.append(time.process_time() - c0)
        par.append(t1 - t0)
        nb.append(t2 - t1)
        total.append(t2 - t0)
        result = (r.Size(), r.TransRelSize(), nonblocking)
        print("  libFAUDES run: %.2f s (Parallel %.2f s, IsNonblocking %.2f s)"
              % (t2 - t0, t1 - t0, t2 - t1), flush=True)
    return {
        "version": faudes.Version(),
        "states": result[0],
        "transitions": result[1],
        "nonblocking": result[2],
        "seconds": total,
        "parallel_seconds": par,
        "nonblocking_seconds": nb,
        "cpu_seconds": cpu,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--machines", type=int, default=10)
    ap.add_argument("--repeat", type=int, default=11, help="runs of ours (default 11)")
    ap.add_argument("--faudes-repeat", type=int, default=3, help="runs of libFAUDES (default 3)")
    ap.add_argument("--ours", help="our sync_nonblocking binary (default: build it)")
    ap.add_argument("--round-trip-repeat", type=int, default=5,
                    help="runs of the file round trip, each form (default 5; 0 skips it)")
    ap.add_argument("--out", default=str(ROOT / "benches" / "out"))
    args = ap.parse_args()
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            import faudes  # noqa: F401
    except ImportError:
        sys.exit("compare_faudes.py: this Python cannot import faudes; run `cargo xtask "
                 "bench-compare` (it sets up .venv) or use .venv/bin/python")

    out = pathlib.Path(args.out)
    paths = write_transfer_line(out / "transfer_line", args.machines)
    print("transfer line of %d machines: %d files in %s"
          % (args.machines, len(paths), out / "transfer_line"))
    binary = pathlib.Path(args.ours) if args.ours else build_ours()

    print("ours: %d runs" % args.repeat, flush=True)
    ours = run_ours(binary, paths, args.repeat)
    trips = {}
    if args.round_trip_repeat > 0:
        des = build(["-p", "cli", "--bin", "des"], pathlib.Path("des"))
        for anonymous in (False, True):
            trips["anonymous" if anonymous else "named"] = run_round_trip(
                des, paths, out, args.round_trip_repeat, anonymous)
    print("libFAUDES: %d runs" % args.faudes_repeat, flush=True)
    theirs = run_faudes(paths, args.faudes_repeat)

    agree = all(ours[k] == theirs[k] for k in ("states", "transitions", "nonblocking"))
    agree = agree and all(trip["nonblocking"] == theirs["nonblocking"] for trip in trips.values())
    med = statistics.median
    o, t = med(ours["seconds"]), med(theirs["seconds"])
    summary = {
        "machines": args.machines,
        "states": ours["states"],
        "transitions": ours["transitions"],
        "nonblocking": ours["nonblocking"],
        "agree": agree,
        "ours_median_seconds": o,
        "ours_sync_median_seconds": med(ours["sync_seconds"]),
        "ours_nonblocking_median_seconds": med(ours["nonblocking_seconds"]),
        "faudes_median_seconds": t,
        "faudes_parallel_median_seconds": med(theirs["parallel_seconds"]),
        "faudes_nonblocking_median_seconds": med(theirs["nonblocking_seconds"]),
        "ratio": t / o,
        "faudes_version": theirs["version"],
        "ours_runs": len(ours["seconds"]),
        "faudes_runs": len(theirs["seconds"]),
    }
    for form, trip in trips.items():
        summary["round_trip_%s" % form] = {
            "median_seconds": med(trip["seconds"]),
            "sync_write_median_seconds": med(trip["sync_seconds"]),
            "read_nonblocking_median_seconds": med(trip["nonblocking_seconds"]),
            "file_bytes": trip["bytes"],
            "runs": len(trip["seconds"]),
            "ratio": t / med(trip["seconds"]),
            "cpu_median_seconds": med(trip["cpu_seconds"]),
            "cpu_ratio": med(theirs["cpu_seconds"]) / med(trip["cpu_seconds"]),
        }
    (out / "compare_faudes.json").write_text(json.dumps(summary, indent=2) + "\n")

    print()
    print("transfer line, %d machines: %d states, %d transitions, nonblocking: %s"
          % (args.machines, ours["states"], ours["transitions"], ours["nonblocking"]))
    print("  %-10s %12s %14s %16s" % ("", "median (s)", "compose (s)", "nonblocking (s)"))
    print("  %-10s %12.4f %14.4f %16.4f" % ("ours", o, summary["ours_sync_median_seconds"],
                                            summary["ours_nonblocking_median_seconds"]))
    print("  %-10s %12.4f %14.4f %16.4f" % ("libFAUDES", t,
                                            summary["faudes_parallel_median_seconds"],
                                            summary["faudes_nonblocking_median_seconds"]))
    print("  ratio (libFAUDES / ours): %.1f" % summary["ratio"])
    for form in trips:
        r = summary["round_trip_%s" % form]
        print("  file round trip, %s states (%.0f MB): %.2f s (sync + write %.2f s, read + "
              "nonblocking %.2f s); ratio (libFAUDES / round trip): %.1f; CPU %.2f s, CPU ratio "
              "%.1f"
              % (form, r["file_bytes"] / 1e6, r["median_seconds"],
                 r["sync_write_median_seconds"], r["read_nonblocking_median_seconds"],
                 r["ratio"], r["cpu_median_seconds"], r["cpu_ratio"]))
    if not agree:
        print("DISAGREEMENT: ours %s, libFAUDES %s"
              % ({k: ours[k] for k in ("states", "transitions", "nonblocking")},
                 {k: theirs[k] for k in ("states", "transitions", "nonblocking")}))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
