#!/usr/bin/env python3
"""Before and after in one run: plans each scenario with two `bimanual` binaries, interleaved
(the order alternates between rounds), and prints the median of the sum of the problems'
`time_s` per binary, with every run's value and the load at the start and the end.

Usage: python3 scripts/ab.py BEFORE_BIN AFTER_BIN [REPS] [SCENARIO,...]
  REPS defaults to 5; the scenarios to the three shipped ones (names in scenarios/).
Build a binary of another commit with `git worktree add /tmp/old COMMIT` and
`cargo build --release -p tasks --bin bimanual` there.
"""
import json, os, statistics, subprocess, sys, tempfile

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if len(sys.argv) < 3:
    sys.exit(__doc__)
bins = {"before": sys.argv[1], "after": sys.argv[2]}
reps = int(sys.argv[3]) if len(sys.argv) > 3 else 5
scen = sys.argv[4].split(",") if len(sys.argv) > 4 else ["toy-vehicle", "toy-vehicle-both", "toy-vehicle-base"]
tmp = tempfile.mkdtemp(prefix="bimanual-ab-")
res = {(b, s): [] for b in bins for s in scen}
load0 = open("/proc/loadavg").read().split()[:3]
for r in range(reps):
    for s in scen:
        order = list(bins.items()) if r % 2 == 0 else list(reversed(list(bins.items())))
        for b, exe in order:
            out = os.path.join(tmp, f"{b}-{s}-{r}")
            run = subprocess.run([exe, "plan", os.path.join(root, "scenarios", s + ".toml"), "--out", out], capture_output=True, text=True)
            if run.returncode != 0:
                sys.exit(f"{b} on {s} failed: {run.stderr[-2000:]}")
            p = json.load(open(os.path.join(out, "plan.json")))
            res[(b, s)].append(sum(pr["time_s"] for m in p["movements"] for pr in m["problems"]))
load1 = open("/proc/loadavg").read().split()[:3]
print("load (1, 5, 15 min) at the start", load0, "at the end", load1)
for s in scen:
    a, b = res[("before", s)], res[("after", s)]
    fmt = lambda v: ", ".join("%.3f" % x for x in v)
    print(f"{s:18s} before median {statistics.median(a):.3f} s [{fmt(a)}]  after median {statistics.median(b):.3f} s [{fmt(b)}]")
