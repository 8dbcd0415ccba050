#!/usr/bin/python3
"""Speed of the working tree against a baseline, from ensemble_bench runs of one command.

Usage: bench/compare.py BASE_NAME BASE_JSON HEAD_JSON [HEAD_JSON...]
Prints CSV: benchmark, BASE's time and HEAD's (the median of each benchmark's
repetitions; with two HEAD runs, before and after the baseline's, the slower of
HEAD's medians, so that HEAD is not favoured by a second draw), the ratio
BASE / HEAD (> 1: HEAD faster) and the unit. Benchmarks present in only one
binary are skipped.
"""
import json
import statistics
import sys


def medians(path):
    runs = {}
    for b in json.load(open(path))["benchmarks"]:
        if b.get("run_type") == "aggregate":
            continue
        t = b["real_time"] if "real_time" in b["name"] else b["cpu_time"]
        runs.setdefault(b["run_name"], (b["time_unit"], []))[1].append(t)
    return {name: (unit, statistics.median(ts)) for name, (unit, ts) in runs.items()}


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    name = sys.argv[1]
    base = medians(sys.argv[2])
    heads = [medians(p) for p in sys.argv[3:]]
    print(f"benchmark,{name},HEAD,{name}/HEAD,unit")
    for bench, (unit, tb) in base.items():
        th = [h[bench][1] for h in heads if bench in h]
        if not th:
            continue
        print(f"{bench},{tb:.4g},{max(th):.4g},{tb / max(th):.3f},{unit}")


if __name__ == "__main__":
    main()
