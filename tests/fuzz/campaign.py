"""Outside fuzz campaign: generated scenario files through ``cosim check`` and ``cosim run``, each in its
own process with a time limit; every outcome checked and counted (not part of the test suite).

    python tests/fuzz/campaign.py --cases 1000 --out /tmp/fuzz [--seed 1] [--jobs 2] [--run-share 0.3]

Cases come from ``tests/fuzz/mutations.py``: field mutations of the shipped scenarios, whole-file
corruptions, and plausible perturbations of short runs (0.5-1 s, one controller). Checks per case:
exit status 0, 1 or 2 (1 counted apart, with its status); no traceback; no signal; no hang (time limit);
on exit 2 one line on stderr naming the file and nothing in the output folder; after a run only the
documented files (no ``*.part``, no ``.replay.log``), and no NaN or inf in any CSV cell, no empty cell
outside the columns README's Outputs names. Writes ``DIR/results.jsonl`` (one line per case) and prints
the counts per outcome; exit 1 when any case broke a rule.
"""

from __future__ import annotations

import argparse
import collections
import concurrent.futures as cf
import csv
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import mutations  # noqa: E402
from checks import empty_columns, inspect_output  # noqa: E402

ROOT = mutations.ROOT


def run_case(i: int, kind: str, label: str, path: Path, out: Path, timeout_s: float) -> dict:
    cmd = [sys.executable, "-m", "cosim.cli"]
    mode = "run" if kind == "run" or i % 10 == 0 else "check"  # a tenth of the bad files go through run too
    cmd += ["run", str(path), "--out", str(out), "--no-figures"] if mode == "run" else ["check", str(path)]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    t0 = time.monotonic()
    proc = subprocess.Popen(
        cmd, cwd=path.parent.parent, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True
    )
    try:
        so, se = proc.communicate(timeout=timeout_s)
        rc = proc.returncode
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)  # the case's own process group
        so, se = proc.communicate()
        rc = None
    rec = {"case": i, "kind": kind, "mode": mode, "label": label, "rc": rc, "s": round(time.monotonic() - t0, 2)}
    stdout, stderr = so.decode("utf-8", "replace"), se.decode("utf-8", "replace")
    problems = []
    if rc is None:
        outcome = "hang"
    elif rc < 0:
        outcome = f"signal {-rc}"
    elif "Traceback" in stderr or "Traceback" in stdout:
        outcome = "traceback"
    elif rc in (0, 1, 2):
        outcome = f"exit {rc}"
    else:
        outcome = f"exit {rc} (unexpected)"
    lines = stderr.strip().splitlines()
    if rc == 2:
        if len(lines) != 1:
            problems.append(f"{len(lines)} lines on stderr")
        elif str(path) not in lines[0]:
            problems.append("stderr does not name the file")
        if out.exists() and any(out.iterdir()):
            problems.append("output written on exit 2")
    stray, bad = inspect_output(out)
    if stray:
        problems.append(f"stray files {stray[:5]}")
    if bad:
        problems.append(f"CSV cells {bad[:5]} ({len(bad)})")
    if rc == 1:
        rows = list(out.rglob("summary.csv"))
        status = set()
        for s in rows:
            with s.open(newline="", encoding="utf-8") as f:
                status |= {r["status"] for r in csv.DictReader(f) if r["status"] != "ok"}
        rec["status"] = sorted(status)
    rec["empty"] = {p.name: sorted(empty_columns(p)) for p in out.rglob("*.csv")} if rc in (0, 1) else {}
    rec.update(outcome=outcome, problems=problems, stderr=lines[-3:] if lines else [])
    if outcome.startswith("exit") and not problems and rc != 1:
        shutil.rmtree(out, ignore_errors=True)
    return rec


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=1000)
    ap.add_argument("--out", default="/tmp/fuzz")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--run-share", type=float, default=0.3, help="share of cases that are plausible short runs")
    ap.add_argument("--file-share", type=float, default=0.2, help="share of whole-file corruptions")
    ap.add_argument("--timeout", type=float, default=180.0, help="a case running longer is a hang [s]")
    args = ap.parse_args()
    base = Path(args.out)
    if base.exists():
        shutil.rmtree(base)
    ws = base / "ws"
    shutil.copytree(mutations.NETWORKS, ws / "networks")
    (ws / "cases").mkdir(parents=True)
    rng = random.Random(args.seed)
    cases = []
    for i in range(args.cases):
        x = rng.random()
        kind = "run" if x < args.run_share else "file" if x < args.run_share + args.file_share else "field"
        label, data = mutations.case(rng, kind)
        path = ws / "cases" / f"c{i:04d}.toml"
        path.write_bytes(data)
        cases.append((i, kind, label, path))
    counts: collections.Counter = collections.Counter()
    broken = 0
    t0 = time.monotonic()
    with (base / "results.jsonl").open("w") as log, cf.ThreadPoolExecutor(args.jobs) as pool:
        runs = base / "runs"
        futs = [pool.submit(run_case, i, k, lab, p, runs / f"c{i:04d}", args.timeout) for i, k, lab, p in cases]
        for n, fut in enumerate(cf.as_completed(futs), 1):
            rec = fut.result()
            log.write(json.dumps(rec) + "\n")
            log.flush()
            counts[(rec["mode"], rec["outcome"])] += 1
            if rec["problems"] or not rec["outcome"].startswith("exit") or "unexpected" in rec["outcome"]:
                broken += 1
                print(f"BROKEN c{rec['case']:04d} {rec['outcome']} {rec['problems']} {rec['label'][:120]} "
                      f"{rec['stderr'][-1:] }", flush=True)  # fmt: skip
            if n % 50 == 0:
                print(f"{n}/{len(cases)} cases, {time.monotonic() - t0:.0f} s", flush=True)
    print(f"\n{len(cases)} cases in {time.monotonic() - t0:.0f} s, seed {args.seed}; broken: {broken}")
    for (mode, outcome), n in sorted(counts.items()):
        print(f"  {mode:5s} {outcome:24s} {n}")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
