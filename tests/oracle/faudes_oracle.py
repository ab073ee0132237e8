#!/usr/bin/env python3
"""Batch runner of the libFAUDES differential-testing oracle (see docs/oracle.md).

Usage: faudes_oracle.py JOBS.json RESULTS.json

JOBS.json is a list of jobs; each job is an object with
  "op":      one of the operations in OPS below,
  "inputs":  paths of .gen files (operands, in order),
  "events":  event names (for "project", "project_statemin"),
  "event_sets": lists of event names (for "decomposable_direct"),
  "output":  path of a .gen file to write the resulting generator to (optional),
  "compare": path of a .gen file (our result) to compare with libFAUDES's result (optional).
The "read" job only reads its input file (as a System, state names on) and answers with
  "generator": its name, states, events with flags, transitions, initial and marked states.
RESULTS.json receives one object per job, in order:
  "ok" (false with "error" when libFAUDES raised), "result" (boolean answers),
  "states", "transitions", "initial", "marked", "deterministic" (of a resulting generator),
  "marked_equal" / "generated_equal" (libFAUDES's LanguageEquality of the result against
  "compare", on marked languages and on generated languages).
All jobs run in one process because starting Python and importing faudes is slow. Nothing is
printed on standard output: faudes writes warnings there on import.
"""

import contextlib
import io
import json
import sys

with contextlib.redirect_stdout(io.StringIO()):
    import faudes

faudes.StateNamesOff()


def load(path, system=False):
    """A generator read from a .gen file; a System keeps the controllable flags."""
    g = faudes.System() if system else faudes.Generator()
    g.Read(path)
    return g


def stats(g):
    return {
        "states": g.Size(),
        "transitions": g.TransRelSize(),
        "initial": g.InitStatesSize(),
        "marked": g.MarkedStatesSize(),
        "deterministic": bool(faudes.IsDeterministic(g)),
    }


def canonical(g):
    """A copy with anonymous states numbered 1..n, so that the file is easy to read back."""
    c = faudes.System(g) if isinstance(g, faudes.System) else faudes.Generator(g)
    c.ClearStateNames()
    c.MinStateIndex()
    return c


def deterministic(g):
    if faudes.IsDeterministic(g):
        return g
    d = faudes.Generator()
    faudes.Deterministic(g, d)
    return d


def language_relation(a, b, generated, relation):
    """LanguageEquality / LanguageInclusion of marked (or generated) languages; works for
    nondeterministic generators (determinized first) and different alphabets (both extended to
    the union, without transitions, which leaves the languages unchanged)."""
    x = faudes.Generator(a)
    y = faudes.Generator(b)
    if generated:
        faudes.MarkAllStates(x)
        faudes.MarkAllStates(y)
    sigma = faudes.EventSet()
    faudes.AlphabetUnion(x.Alphabet(), y.Alphabet(), sigma)
    x.InsEvents(sigma)
    y.InsEvents(sigma)
    return bool(relation(deterministic(x), deterministic(y)))


def equality(a, b, generated=False):
    return language_relation(a, b, generated, faudes.LanguageEquality)


def inclusion(a, b, generated=False):
    return language_relation(a, b, generated, faudes.LanguageInclusion)


def parallel(gens):
    r = faudes.Generator(gens[0])
    for g in gens[1:]:
        out = faudes.Generator()
        faudes.Parallel(r, g, out)
        r = out
    return r


def event_set(names):
    s = faudes.EventSet()
    for n in names:
        s.Insert(n)
    return s


def project(g, events):
    r = faudes.Generator()
    faudes.Project(g, event_set(events), r)
    return r


def lift(spec, plant):
    """The spec over the plant's alphabet (self-loops of the missing events), as SupCon and
    IsControllable require equal alphabets."""
    s = faudes.Generator(spec)
    faudes.InvProject(s, plant.Alphabet())
    return s


def op_parallel(job):
    return parallel([load(p) for p in job["inputs"]]), {}


def op_product(job):
    a, b = (load(p) for p in job["inputs"])
    r = faudes.Generator()
    faudes.Product(a, b, r)
    return r, {}


def op_project(job):
    return project(load(job["inputs"][0]), job["events"]), {}


def op_project_statemin(job):
    r = faudes.Generator()
    faudes.StateMin(project(load(job["inputs"][0]), job["events"]), r)
    return r, {}


def op_supcon(job):
    plant = load(job["inputs"][0], system=True)
    spec = lift(load(job["inputs"][1]), plant)
    r = faudes.System()
    faudes.SupCon(plant, spec, r)
    return r, {}


def op_is_controllable(job):
    plant = load(job["inputs"][0], system=True)
    cand = lift(load(job["inputs"][1]), plant)
    return None, {"result": bool(faudes.IsControllable(plant, cand))}


def op_is_nonblocking(job):
    return None, {"result": bool(faudes.IsNonblocking(load(job["inputs"][0])))}


def op_language_equality(job):
    a, b = (load(p) for p in job["inputs"])
    return None, {"result": equality(a, b), "generated": equality(a, b, generated=True)}


def op_language_inclusion(job):
    a, b = (load(p) for p in job["inputs"])
    return None, {"result": inclusion(a, b), "generated": inclusion(a, b, generated=True)}


def op_deterministic(job):
    r = faudes.Generator()
    faudes.Deterministic(load(job["inputs"][0]), r)
    return r, {}


def op_statemin(job):
    r = faudes.Generator()
    faudes.StateMin(load(job["inputs"][0]), r)
    return r, {}


def op_trim(job):
    r = load(job["inputs"][0], system=True)
    faudes.Trim(r)
    return r, {}


def op_decomposable_direct(job):
    """LanguageEquality(A, Project(A, E_1) || ... || Project(A, E_n)), marked ("result") and
    generated ("generated"); the composition is returned as the resulting generator."""
    a = load(job["inputs"][0])
    team = parallel([project(a, e) for e in job["event_sets"]])
    return team, {"result": equality(a, team), "generated": equality(a, team, generated=True)}


def op_parallel_stats(job):
    r = parallel([load(p) for p in job["inputs"]])
    return r, {"result": bool(faudes.IsNonblocking(r))}


def label(q):
    """A state as ToLists gives it: its name, or "#index" for an anonymous state."""
    return "#%d" % q if isinstance(q, int) else q


def op_read(job):
    """The generator a .gen file holds, as libFAUDES's System reader reads it (state names on):
    states, events with their flags, transitions, initial and marked states, by label."""
    g = faudes.System()
    g.StateNamesEnabled(True)
    g.Read(job["inputs"][0])
    q, sigma, _, delta, q0, qm = g.ToLists()
    return None, {"generator": {
        "name": g.Name(),
        "states": [label(x) for x in q],
        "events": [[e, bool(g.Controllable(e)), bool(g.Observable(e))] for e in sigma],
        "transitions": [[label(a), e, label(b)] for a, e, b in delta],
        "initial": [label(x) for x in q0],
        "marked": [label(x) for x in qm],
    }}


OPS = {
    "parallel": op_parallel,
    "product": op_product,
    "project": op_project,
    "project_statemin": op_project_statemin,
    "supcon": op_supcon,
    "is_controllable": op_is_controllable,
    "is_nonblocking": op_is_nonblocking,
    "language_equality": op_language_equality,
    "language_inclusion": op_language_inclusion,
    "deterministic": op_deterministic,
    "statemin": op_statemin,
    "trim": op_trim,
    "decomposable_direct": op_decomposable_direct,
    "parallel_stats": op_parallel_stats,
    "read": op_read,
}


def run(job):
    op = OPS.get(job.get("op"))
    if op is None:
        return {"ok": False, "error": "unknown operation %r" % job.get("op")}
    try:
        gen, out = op(job)
        if gen is not None:
            out.update(stats(gen))
            if job.get("output"):
                canonical(gen).Write(job["output"])
            if job.get("compare"):
                ours = load(job["compare"])
                out["marked_equal"] = equality(gen, ours)
                out["generated_equal"] = equality(gen, ours, generated=True)
        out["ok"] = True
        return out
    except Exception as e:  # libFAUDES raises faudes.Error / RuntimeError on bad input
        return {"ok": False, "error": "%s: %s" % (type(e).__name__, e)}


def main(argv):
    if len(argv) != 3:
        sys.stderr.write("usage: faudes_oracle.py JOBS.json RESULTS.json\n")
        return 2
    with open(argv[1]) as f:
        jobs = json.load(f)
    # libFAUDES prints exceptions on stdout too; keep stdout clean for whoever reads it.
    with contextlib.redirect_stdout(sys.stderr):
        results = [run(job) for job in jobs]
    with open(argv[2], "w") as f:
        json.dump(results, f)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
