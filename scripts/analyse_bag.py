#!/usr/bin/env python3
"""Metrics and paper-style figures of one recorded run.

    analyse_bag.py BAG [--ns wt1 ...] [--json OUT.json] [--plot OUT_DIR] [--window T0 T1]
                   [--event T] [--settle-band 0.02 speed=0.001 ...] [--rating V_rated=690 ...]

BAG is a rosbag2 directory (MCAP or sqlite3) or an .mcap file written by the simulator. Prints, per
turbine, a table of steady values (before the event and at the end), extrema, the peak excursion
after the event and its time, settling times, the dominant oscillation frequency, damping and
duration (speed, torsional torque, power) and the energy delivered; ``--json`` writes the same
numbers, ``--plot`` one PNG per figure set (000 Fig. 6-7, 001 Figs. 7-9, 002 Figs. 13-16 style).
Exit status 2 on a bad argument or an unreadable bag.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from dfig_plant.analysis.report import add_cli_options, analyse_run, format_run_table, options_from_cli
from dfig_plant.analysis.runs import BagReadError, bases_and_source, read_bag


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bag", help="rosbag2 directory or .mcap file")
    ap.add_argument("--ns", nargs="+", metavar="NS", help="turbine namespaces (default: all in the bag)")
    ap.add_argument("--json", metavar="OUT.json", help="write the metrics as JSON")
    ap.add_argument("--plot", metavar="OUT_DIR", help="write PNG figures into this directory")
    ap.add_argument("--figures", nargs="+", metavar="SET",
                    help="figure sets to draw (default: those that fit: fault, wind_step, shaft, overview)")
    ap.add_argument("--quiet", action="store_true", help="no table on stdout")
    add_cli_options(ap)
    args = ap.parse_args(argv)
    try:
        opts, ratings = options_from_cli(args)
        data = read_bag(args.bag, namespaces=args.ns)
        bases, bases_src = bases_and_source(ratings, data.custom_data)
        names = [n.strip("/") for n in args.ns] if args.ns else sorted(data.runs)
        runs = [data.run(n) for n in names] if names else [data.run()]
    except (ValueError, BagReadError) as exc:
        print(f"analyse_bag: {exc}", file=sys.stderr)
        return 2
    result = {"bag": str(Path(args.bag)), "bases": bases._asdict(), "bases_source": bases_src,
              "other_topics": data.other_topics,
              "turbines": {}, "figures": []}
    for run in runs:
        m = analyse_run(run, bases, opts)
        result["turbines"][run.name] = m
        if not args.quiet:
            print(format_run_table(m))
            print()
    if args.plot:
        from dfig_plant.analysis.plots import FIGURES, save_figure_sets

        bad = [f for f in args.figures or () if f not in FIGURES]
        if bad:
            print(f"analyse_bag: unknown figure set(s) {', '.join(bad)}; allowed: {', '.join(FIGURES)}",
                  file=sys.stderr)
            return 2
        for run in runs:
            m = result["turbines"][run.name]
            paths = save_figure_sets([run], args.plot, prefix=run.name.replace("/", "_"), bases=bases,
                                     window=opts.window, events=(m["t_event"], m["t_clear"]), which=args.figures)
            result["figures"] += [str(p) for p in paths]
        if not args.quiet:
            print("figures: " + ", ".join(result["figures"]))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(result, indent=1, allow_nan=False) + "\n")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:  # output piped into head & co.
        sys.exit(0)
