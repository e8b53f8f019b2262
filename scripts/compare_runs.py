#!/usr/bin/env python3
"""Compare recorded runs: overlay plot and a table of differences (000 Table 1 style).

    compare_runs.py BAG1 BAG2 ... [--labels L1 L2 ...] [--ns wt1] [--plot OUT.png]
                    [--figure auto|fault|wind_step|shaft|overview] [--json OUT.json] [--window T0 T1]

Each bag contributes its turbine ``--ns`` (default: its first turbine; a single bag with several
turbines compares its turbines). The table gives, per quantity (speed pu, grid current rms kA,
active power MW, reactive power Mvar), the steady value before the event and at the end of each
run ("initial-steady", as 000 Table 1 reports 6 m/s and 10 m/s values) and the absolute
differences from the first run, then the peaks after the event with their times.
Exit status 2 on a bad argument or an unreadable bag.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from dfig_plant.analysis.report import add_cli_options, analyse_run, compare, format_comparison, options_from_cli
from dfig_plant.analysis.runs import BagReadError, bases_and_source, read_bag


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bags", nargs="+", help="rosbag2 directories or .mcap files")
    ap.add_argument("--labels", nargs="+", help="one label per run (default: bag names)")
    ap.add_argument("--ns", help="turbine namespace to take from every bag")
    ap.add_argument("--plot", metavar="OUT.png", help="write the overlay figure")
    ap.add_argument("--figure", default="auto", help="figure set of the overlay (default auto)")
    ap.add_argument("--json", metavar="OUT.json", help="write per-run metrics and the differences as JSON")
    ap.add_argument("--quiet", action="store_true", help="no table on stdout")
    add_cli_options(ap)
    args = ap.parse_args(argv)
    try:
        opts, ratings = options_from_cli(args)
        runs, names, all_bases, sources = [], [], [], []
        for bag in args.bags:
            data = read_bag(bag, namespaces=[args.ns] if args.ns else None)
            b, src = bases_and_source(ratings, data.custom_data)
            if args.ns is None and len(args.bags) == 1 and len(data.runs) > 1:
                picked = [data.run(n) for n in sorted(data.runs)]
            else:
                picked = [data.run(args.ns)]
            for r in picked:
                runs.append(r)
                all_bases.append(b)
                sources.append(src)
                names.append(Path(bag).name + (f"/{r.name}" if len(picked) > 1 else ""))
        if len(runs) < 2:
            raise ValueError(f"{len(runs)} run to compare; allowed: at least two (several bags, or one bag "
                             "with several turbines)")
        labels = args.labels or names
        if len(labels) != len(runs):
            raise ValueError(f"{len(labels)} labels for {len(runs)} runs; allowed: one label per run")
    except (ValueError, BagReadError) as exc:
        print(f"compare_runs: {exc}", file=sys.stderr)
        return 2
    metrics = [analyse_run(r, b, opts) for r, b in zip(runs, all_bases)]
    cmp = compare(metrics, labels)
    if not args.quiet:
        print(format_comparison(cmp))
    result = {"bags": args.bags, "labels": list(labels), "comparison": cmp,
              "runs": [{"label": lab, "turbine": r.name, "bases": b._asdict(), "bases_source": src, "metrics": m}
                       for lab, r, m, b, src in zip(labels, runs, metrics, all_bases, sources)]}
    if args.plot:
        from dfig_plant.analysis.plots import FIGURES, overlay

        if args.figure != "auto" and args.figure not in FIGURES:
            print(f"compare_runs: --figure {args.figure!r}; allowed: auto, {', '.join(FIGURES)}", file=sys.stderr)
            return 2
        events = sorted({m["t_event"] for m in metrics} | {m["t_clear"] for m in metrics if m["t_clear"] is not None})
        path = overlay(runs, args.plot, labels, args.figure, all_bases, opts.window, events)
        result["figure"] = None if path is None else str(path)
        if not args.quiet:
            print(f"figure: {path}" if path else "figure: no common signal to plot")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(result, indent=1, allow_nan=False) + "\n")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:  # output piped into head & co.
        sys.exit(0)
