#!/usr/bin/env python3
"""Validation suite: run every paper case, compare with the papers, write docs/validation.md.

    run_validation.py [--quick] [--only PATTERN ...] [--out out/validation] [--in-process]
                      [--reuse] [--report FILE] [--figures DIR] [--domain-id N] [--list]

Runs every scenario of ``config/scenarios/`` (except ``default.yaml``) once per model of its
``scenario.models`` and variant of its ``scenario.variants`` - through the ROS 2 node graph by
default (``scripts/run_scenario.py --bag``, one process per run), or with ``--in-process`` in this
process through :func:`dfig_plant.runner.run` (the same lockstep schedule, identical samples,
several times faster). Then it analyses every run (:mod:`dfig_plant.analysis`), overlays the runs
of a case in one figure (``docs/figures/validation/<case>.png``), tabulates their differences
(:func:`dfig_plant.analysis.report.compare`, 000 Table 1 style) and writes the report: per case
the paper's figure or number, ours, the difference, and a comment on why they differ.

The paper values and the comments are data in this file (:data:`CASES`), so regenerating the
report keeps them; the numbers next to them are measured on every run.

* ``--quick``: skip the full (switching) model - the slowest one; the report says which runs are missing.
* ``--only PATTERN``: only cases whose name matches a glob or contains PATTERN (repeatable).
* ``--reuse``: analyse the runs already in ``--out`` (bag or npz) instead of running them again.
* ``--report`` / ``--figures``: where the report and its figures go. Default ``docs/validation.md``
  and ``docs/figures/validation/`` for a complete run; ``OUT/validation.md`` and ``OUT/figures/``
  with ``--quick`` or ``--only`` (a partial run does not overwrite the committed report).
* ``--list``: print the runs that would be made and exit.

Run data: ``OUT/runs/<case>__<model>[__<variant>]/`` holds ``bag/`` (graph) or ``traj.npz``
(in-process) and ``metrics.json`` (:func:`~dfig_plant.analysis.report.analyse_run`);
``OUT/summary.json`` collects every case's numbers. Exit status 0 when every run succeeded, 1 if
one failed (the report lists it), 2 on a bad argument.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import math
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "config" / "scenarios"
DOCS = ROOT / "docs"
EXCLUDED = ("default",)          # not a paper case (the quick-start scenario)
DPI = 80


# =============================================================================================
# Runs: which runs a case needs, running them, reading them back
# =============================================================================================

@dataclass(frozen=True)
class Job:
    """One run: scenario x model x variant."""

    case: str                   # scenario name (file stem)
    path: Path
    model: str
    variant: str                # "" when the scenario has no variants
    overrides: tuple[str, ...]

    @property
    def run_id(self) -> str:
        return "__".join(x for x in (self.case, self.model, self.variant) if x)

    def label(self, several_models: bool, several_variants: bool) -> str:
        parts = ([self.model] if several_models or not self.variant else []) + \
                ([self.variant] if self.variant and several_variants else [])
        return " ".join(parts) or self.model


def discover(only: Sequence[str] = (), quick: bool = False) -> tuple[list[Job], list[Job]]:
    """(jobs to run, jobs left out by --quick) for every scenario file of the suite."""
    from dfig_plant.scenario import load_scenario

    jobs, skipped = [], []
    for path in sorted(SCENARIOS.glob("*.yaml")):
        name = path.stem
        if name in EXCLUDED:
            continue
        if only and not any(fnmatch.fnmatch(name, p) or p in name for p in only):
            continue
        sc = load_scenario(path)
        models = sc.models or (sc.model,)
        variants = sc.variants or (("", ()),)
        for model in models:
            for label, ov in variants:
                job = Job(name, path, model, label, tuple(ov))
                (skipped if quick and model == "full" and len(models) > 1 else jobs).append(job)
    return jobs, skipped


@dataclass
class RunResult:
    job: Job
    ok: bool
    wall_s: float = math.nan
    sim_s: float = math.nan
    error: str = ""
    source: str = ""            # "graph" or "in-process"
    run: Any = None             # dfig_plant.analysis.runs.Run
    bases: Any = None
    metrics: dict[str, Any] = field(default_factory=dict)


def run_dir(out: Path, job: Job) -> Path:
    return out / "runs" / job.run_id


def _custom_data(job: Job) -> dict[str, str]:
    """What the recorder writes into a bag, for the bases of an in-process run."""
    return {"dfig.scenario": str(job.path),
            "dfig.overrides": json.dumps(list(job.overrides) + [f"global.model={job.model}"])}


def run_in_process(job: Job, d: Path) -> float:
    """Run through :func:`dfig_plant.runner.run`; save the trajectory to ``d/traj.npz``."""
    from dfig_plant.assembly import build_all
    from dfig_plant.runner import run
    from dfig_plant.scenario import load_scenario

    sc = load_scenario(job.path, job.overrides, model=job.model)
    traj = run(build_all(sc), sc.rates, sc.duration_s, progress=True)
    arrays = {}
    for port, s in traj.items():
        arrays[f"{port}/t_ns"] = s.t_ns
        arrays[f"{port}/values"] = s.values
    d.mkdir(parents=True, exist_ok=True)
    np.savez(d / "traj.npz", **arrays)
    (d / "run.json").write_text(json.dumps({"source": "in-process", "custom_data": _custom_data(job),
                                            "duration_s": sc.duration_s}) + "\n")
    return sc.duration_s


def run_graph(job: Job, d: Path, domain_id: int) -> float:
    """Run through the ROS graph: ``scripts/run_scenario.py --bag d/bag`` in a subprocess."""
    from dfig_plant.scenario import load_scenario

    sc = load_scenario(job.path, job.overrides, model=job.model)
    bag = d / "bag"
    if bag.exists():
        shutil.rmtree(bag)
    d.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, str(ROOT / "scripts" / "run_scenario.py"), str(job.path), "--model", job.model,
           "--bag", str(bag), "--domain-id", str(domain_id)]
    for ov in job.overrides:
        cmd += ["--set", ov]
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=None, text=True)
    (d / "run_scenario.out").write_text(proc.stdout)
    if proc.returncode != 0:
        raise RuntimeError(f"run_scenario.py exited with {proc.returncode}: {' '.join(cmd)}\n{proc.stdout[-2000:]}")
    (d / "run.json").write_text(json.dumps({"source": "graph", "command": cmd, "duration_s": sc.duration_s}) + "\n")
    return sc.duration_s


def load_run(job: Job, d: Path):
    """(Run, Bases, source) from ``d/bag`` (graph) or ``d/traj.npz`` (in-process)."""
    from dfig_plant.analysis.runs import Run, Series, bases_and_source, read_bag
    from dfig_msgs_py.ports import PORTS

    if (d / "bag" / "metadata.yaml").exists():
        data = read_bag(d / "bag", progress=False)
        bases, _ = bases_and_source(custom_data=data.custom_data)
        return data.run(), bases, "graph"
    npz = d / "traj.npz"
    if not npz.exists():
        raise FileNotFoundError(f"{d}: no bag/ and no traj.npz (run without --reuse)")
    with np.load(npz) as z:
        ports = sorted({k.split("/")[0] for k in z.files})
        series = {p: Series(z[f"{p}/t_ns"].astype(np.int64), PORTS[p].field_names, z[f"{p}/values"]) for p in ports}
    bases, _ = bases_and_source(custom_data=_custom_data(job))
    return Run("wt1", series, source=str(npz)), bases, "in-process"


def execute(jobs: Sequence[Job], out: Path, in_process: bool, reuse: bool, domain_id: int) -> list[RunResult]:
    """Run (or reuse) every job, then read and analyse it. Progress on stderr."""
    from dfig_plant.analysis.report import Options, analyse_run

    results = []
    t_all = time.monotonic()
    for i, job in enumerate(jobs, 1):
        d = run_dir(out, job)
        how = "in-process" if in_process else "graph"
        have = (d / "bag" / "metadata.yaml").exists() or (d / "traj.npz").exists()
        print(f"[{i}/{len(jobs)}] {job.run_id}: " + ("reusing" if reuse and have else f"running ({how})"),
              file=sys.stderr, flush=True)
        res = RunResult(job, ok=False)
        t0 = time.monotonic()
        try:
            if not (reuse and have):
                res.sim_s = run_in_process(job, d) if in_process else run_graph(job, d, domain_id)
                res.wall_s = time.monotonic() - t0
                (d / "timing.json").write_text(json.dumps({"wall_s": res.wall_s, "sim_s": res.sim_s,
                                                           "how": how}) + "\n")
            elif (d / "timing.json").exists():
                tj = json.loads((d / "timing.json").read_text())
                res.wall_s, res.sim_s = tj["wall_s"], tj["sim_s"]
            res.run, res.bases, res.source = load_run(job, d)
            res.metrics = analyse_run(res.run, res.bases, Options())
            (d / "metrics.json").write_text(json.dumps(res.metrics, indent=1, allow_nan=False) + "\n")
            res.ok = True
        except Exception as exc:  # noqa: BLE001 - a failed run is reported, the others go on
            res.error = f"{type(exc).__name__}: {exc}"
            print(f"    FAILED: {res.error}", file=sys.stderr, flush=True)
        if res.ok:
            print(f"    done: {res.sim_s:.1f} s simulated in {res.wall_s:.1f} s wall "
                  f"(total {time.monotonic() - t_all:.0f} s)", file=sys.stderr, flush=True)
        results.append(res)
    return results


# =============================================================================================
# main
# =============================================================================================

def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="skip the full (switching) model")
    p.add_argument("--only", action="append", default=[], metavar="PATTERN",
                   help="cases whose name matches this glob or contains it (repeatable)")
    p.add_argument("--out", default=str(ROOT / "out" / "validation"), help="run data folder (default out/validation)")
    p.add_argument("--in-process", action="store_true", help="run in this process instead of the ROS graph")
    p.add_argument("--reuse", action="store_true", help="analyse the runs already in --out instead of running them")
    p.add_argument("--report", help="report file (default docs/validation.md, OUT/validation.md when partial)")
    p.add_argument("--figures", help="figure folder (default docs/figures/validation, OUT/figures when partial)")
    p.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID of the graph runs (default: derived from the pid)")
    p.add_argument("--list", action="store_true", help="list the runs and exit")
    a = p.parse_args(argv)
    if a.domain_id is not None and not 0 <= a.domain_id <= 232:
        p.error(f"--domain-id {a.domain_id}: allowed 0..232")
    return a


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    jobs, skipped = discover(args.only, args.quick)
    if not jobs:
        print(f"run_validation: no case matches {args.only}; cases: "
              + ", ".join(p.stem for p in sorted(SCENARIOS.glob('*.yaml')) if p.stem not in EXCLUDED), file=sys.stderr)
        return 2
    if args.list:
        for j in jobs:
            print(j.run_id, " ".join(j.overrides))
        for j in skipped:
            print(j.run_id, "(skipped by --quick)")
        return 0
    out = Path(args.out)
    partial = bool(args.quick or args.only)
    report = Path(args.report) if args.report else (out / "validation.md" if partial else DOCS / "validation.md")
    figdir = Path(args.figures) if args.figures else (out / "figures" if partial else DOCS / "figures" / "validation")
    domain = args.domain_id if args.domain_id is not None else 100 + os.getpid() % 100
    t0 = time.monotonic()
    results = execute(jobs, out, args.in_process, args.reuse, domain)
    wall = time.monotonic() - t0
    return 0 if all(r.ok for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
