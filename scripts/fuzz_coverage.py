#!/usr/bin/python3
"""Coverage against executions of a scripts/fuzz.sh run, from libFuzzer's logs.

Usage: /usr/bin/python3 scripts/fuzz_coverage.py build-asan docs/figures/fuzz-coverage.png
Reads BUILD/config.log and BUILD/cli.log (libFuzzer's "#N ... cov: C ft: F" lines).
"""
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

build, out = sys.argv[1], sys.argv[2]
line = re.compile(r"^#(\d+)\s+(\w+)\s+cov: (\d+) ft: (\d+)")
fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
for ax, target in zip(axes, ["config", "cli"]):
    n, cov, ft = [], [], []
    finding = False
    with open(f"{build}/{target}.log", errors="replace") as f:
        for l in f:
            finding = finding or "ERROR:" in l or "deadly signal" in l
            m = line.match(l)
            if m:
                n.append(int(m.group(1)))
                cov.append(int(m.group(3)))
                ft.append(int(m.group(4)))
    ax.plot(n, cov, label="edges (cov)")
    ax.plot(n, ft, label="features (ft)")
    ax.set_xscale("log")
    ax.set_xlabel("inputs executed")
    verdict = "a finding (see the log)" if finding else "no finding"
    ax.set_title(f"{target}_fuzz: {n[-1] if n else 0} inputs, {verdict}")
    ax.grid(True, alpha=0.3)
    ax.legend()
axes[0].set_ylabel("count")
fig.tight_layout()
fig.savefig(out, dpi=110)
