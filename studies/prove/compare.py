#!/usr/bin/env python3
"""Proven box fates (comanip prove CSV) against sampled fates (comanip roa CSV).

Usage: compare.py PROVE.csv ROA.csv
PROVE.csv is the --out CSV of comanip prove or its --timing file (whose leaf rows carry
their boxes: the leaves of a run stopped early). Prints, for every sample inside a leaf
box, the table proven fate x sampled fate, the samples in no leaf box, and
exits 1 if a sample that ends singular or outside the domain lies in a box proven to
converge, or a converged (or certified) sample lies in a box proven to fail.
"""
import csv
import math
import sys
from collections import Counter


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def main():
    boxes = [b for b in rows(sys.argv[1]) if b.get("eps1_lo")]  # a --timing file's splits have no box
    samples = rows(sys.argv[2])
    table = Counter()
    bad = outside = 0
    for s in samples:
        p = (math.radians(float(s["eps1_deg"])), math.radians(float(s["eps2_deg"])), float(s["d_hat"]))
        for b in boxes:
            lo = (float(b["eps1_lo"]), float(b["eps2_lo"]), float(b["d_hat_lo"]))
            hi = (float(b["eps1_hi"]), float(b["eps2_hi"]), float(b["d_hat_hi"]))
            if all(lo[i] <= p[i] <= hi[i] for i in range(3)):
                table[(b["fate"], s["fate"])] += 1
                if b["fate"] == "converges" and s["fate"] in ("singular", "domain_exit"):
                    bad += 1
                if b["fate"] == "fails" and s["fate"] in ("converged", "certified"):
                    bad += 1
                break
        else:
            outside += 1
    for (proven, sampled), n in sorted(table.items()):
        print(f"proven {proven:<11} sampled {sampled:<12} {n}")
    print(f"samples in no leaf box {outside}")
    print(f"contradictions {bad}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
