#!/usr/bin/python3
"""Peers of comanip's trajectory benchmark, measured in one run.

The reduced closed loop (33)-(39) with the fig8 parameters (horizon 60 s) is
integrated by comanip (CVODE Adams, odeint Dormand-Prince 5(4), DOP853, and
the same Dormand-Prince and DOP853 in SIMD lanes on a batch of 1024 copies of
the start, time per trajectory = time per batch / 1024; all timed by
bench/ensemble_bench) and by SciPy: solve_ivp with RK45, DOP853 and LSODA, and
scipy.integrate.odeint (ODEPACK LSODA). Every integrator gets the same
equations, initial state, rtol and atol = rtol / 100.

The right-hand side below is the one of src/comanip/model/reduced.hpp and
coordination.hpp (psi as derived, (34) in docs/paper-notes.md), written again
in Python because the peers need it; its parameters are read from the metadata
of a comanip CSV, and the final states of every peer are checked against
comanip's, so a difference in the equations cannot go unnoticed.

Prints, and writes to OUT_DIR:
  peers.csv            time per trajectory of every backend at rtol 1e-8 and
                       the ratio peer : comanip (how many times faster comanip is)
  work-precision.csv   error of the final state against a tight-tolerance
                       reference, and time per trajectory, for every backend
                       at rtol 1e-4, 1e-6, 1e-8, 1e-10
  speed.csv            comanip's own figures: the sweep engine against bare
                       trajectories on the same starts, thread scaling, and
                       the time of the right-hand-side evaluations alone
                       (the arithmetic limit) against a whole trajectory
  sweep.csv            the sweep a user runs (the whole `comanip roa` process,
                       one thread, DOP853, fig8, 50000 starts in |eps_i| <=
                       28.65 deg, d_hat in [0.3, 0.8] m, horizon 60 s) with its
                       default output grid and with dt_out = 60 s, against
                       SciPy's solve_ivp RK45 on the first SWEEP_PEER_STARTS of
                       the same starts (same equations, rtol 1e-8, atol 1e-10)
Usage: bench/peers.py BUILD_DIR BENCH_JSON OUT_DIR
  BENCH_JSON: ensemble_bench --benchmark_format=json output of the same run
  (bench/run.sh does both).
"""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import odeint, solve_ivp

RTOLS = [1e-4, 1e-6, 1e-8, 1e-10]
SWEEP = ["roa", "--samples", "50000", "--eps1-deg=-28.65:28.65", "--eps2-deg=-28.65:28.65", "--d-hat", "0.3:0.8",
         "--no-stop-certified", "--set", "integrator.horizon=60", "--set", "run.integrator=dop853"]
SWEEP_PEER_STARTS = 40
HORIZON = 60.0
AGREE = 1e-5  # |peer - comanip| at rtol 1e-8: global error ~ 1e3 rtol on this loop


def read_csv(path):
    """A comanip CSV: its '# key: value' metadata and its rows as dicts."""
    meta, rows = {}, []
    with open(path) as f:
        for line in f:
            if line.startswith("# "):
                key, _, value = line[2:].partition(": ")
                meta[key] = value.strip()
            else:
                rows.append(line)
    return meta, list(csv.DictReader(rows))


def comanip_run(comanip, backend, rtol, extra=()):
    """comanip simulate's final state and metadata for fig8 at rtol."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run.csv")
        subprocess.run([comanip, "simulate", "--scenario", "fig8", "--integrator", backend,
                        "--set", f"integrator.horizon={HORIZON}", "--set", f"integrator.dt_out={HORIZON}",
                        "--set", f"integrator.rtol={rtol!r}", "--set", f"integrator.atol={rtol / 100!r}",
                        "--set", "integrator.max_steps=10000000", *extra, "--out", out],
                       check=True, stderr=subprocess.DEVNULL)
        meta, table = read_csv(out)
    last = table[-1]
    if meta["status"] != "completed" or abs(float(last["t"]) - HORIZON) > 1e-9:
        sys.exit(f"peers: comanip {backend} did not complete: {meta.get('status_message')}")
    x = np.array([float(last["eps1"]), float(last["eps2"]), float(last["delta_hat"]), float(last["phi_o"])])
    return meta, x


class Reduced:
    """The reduced closed loop, parameters from comanip's metadata."""

    def __init__(self, m):
        for key, kind in (("motion.phi_dot.kind", "sinusoid"), ("motion.v_o.kind", "constant")):
            if m[key] != kind:
                sys.exit(f"peers: {key} = {m[key]}, expected {kind}")
        if m["adapt.enabled"] != "true" or float(m["adapt.t_on"]) != 0 or m["adapt.t_off"] != "inf":
            sys.exit("peers: the adaptive law must be on for all t")
        g = lambda k: float(m[k])
        self.delta = 1.0 / g("plant.d")
        self.kp1, self.kp2, self.fd = g("force.k_p1"), g("force.k_p2"), g("force.f_d")
        self.ke1, self.ke2, self.kd = g("adapt.k_eps1"), g("adapt.k_eps2"), g("adapt.k_delta")
        self.w0, self.wa = g("motion.phi_dot.value"), g("motion.phi_dot.amplitude")
        self.ww, self.wp = g("motion.phi_dot.omega"), math.radians(g("motion.phi_dot.phase_deg"))
        self.vo = g("motion.v_o.value")
        self.x0 = [math.radians(g("initial.eps1_deg")), math.radians(g("initial.eps2_deg")),
                   1.0 / g("initial.d_hat"), math.radians(g("initial.phi_o_deg"))]

    def rhs(self, t, x):
        e1, e2, dh = x[0], x[1], x[2]
        c1, s1, c2, s2 = math.cos(e1), math.sin(e1), math.cos(e2), math.sin(e2)
        vw = 0.5 * (self.w0 + self.wa * math.sin(self.ww * t + self.wp)) / dh  # (17), (32)
        D = self.kp1 * c1 * c1 + self.kp2 * c2 * c2
        xi = (self.kp1 * s1 * c1 + self.kp2 * s2 * c2) / D  # (35)
        psi = ((c2 - c1) * self.vo + (c2 + c1) * vw + xi * ((s2 - s1) * self.vo + (s1 + s2) * vw)
               + self.fd * self.kp1 * self.kp2 * (c2 - c1) * (s1 * c2 - c1 * s2) / D)  # (34) derived
        a = (dh - self.delta) * psi  # (39)
        return [a - self.ke1 * e1, a - self.ke2 * e2, -self.kd * (e1 + e2) * psi, self.delta * psi]


def timed(fn, min_time=1.0, blocks=5):
    """Seconds per call of fn, and its last result: the fastest of `blocks` blocks
    of repeated calls, each at least min_time / blocks long (the machine is shared:
    the minimum is the figure least disturbed by others, as for ensemble_bench)."""
    best, r = math.inf, None
    for _ in range(blocks):
        n, t0 = 0, time.perf_counter()
        while True:
            r = fn()
            n += 1
            dt = time.perf_counter() - t0
            if dt >= min_time / blocks:
                break
        best = min(best, dt / n)
    return best, r


def peer_runs(model, rtol):
    atol = rtol / 100
    def ivp(method):
        def go():
            s = solve_ivp(model.rhs, (0.0, HORIZON), model.x0, method=method, rtol=rtol, atol=atol)
            if s.status != 0:
                sys.exit(f"peers: solve_ivp {method} failed: {s.message}")
            return s.y[:, -1]
        return go
    def lsoda_odeint():
        y = odeint(model.rhs, model.x0, [0.0, HORIZON], rtol=rtol, atol=atol, tfirst=True, mxstep=10**7)
        return y[-1]
    return {"scipy RK45": ivp("RK45"), "scipy DOP853": ivp("DOP853"), "scipy LSODA": ivp("LSODA"),
            "scipy odeint": lsoda_odeint}


def sweep_seconds(comanip, extra, out):
    """Wall seconds of one whole `comanip roa` process (SWEEP + extra, one thread), rows into out."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    t0 = time.perf_counter()
    subprocess.run([comanip, *SWEEP, *extra, "--out", out], check=True, env=env,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def sweep_starts(out):
    """The sweep's CSV at out: its metadata and its starts (eps1, eps2 in rad, d_hat)."""
    meta, rows = read_csv(out)
    return meta, [(math.radians(float(r["eps1_deg"])), math.radians(float(r["eps2_deg"])), float(r["d_hat"]))
                  for r in rows]


def sweep_runs(comanip, out_dir):
    """The whole `comanip roa` process, one thread, default grid and dt_out = 60 s:
    seconds per trajectory (the fastest of 3 runs each, alternating), and the starts."""
    best = {"default": math.inf, "dt_out=60": math.inf}
    out = os.path.join(out_dir, "sweep-rows.csv")
    for _ in range(3):
        for name, extra in (("default", []), ("dt_out=60", ["--set", "integrator.dt_out=60"])):
            print(f"peers: comanip {' '.join(SWEEP)} {' '.join(extra)}", file=sys.stderr)
            best[name] = min(best[name], sweep_seconds(comanip, extra, out))
    meta, starts = sweep_starts(out)
    n = len(starts)
    return {k: v / n for k, v in best.items()}, meta, starts


def sweep_peer(meta, starts):
    """SciPy RK45 on the sweep's first starts: seconds per trajectory (mean over them, each timed alone)."""
    model = Reduced(meta)
    total = 0.0
    for e1, e2, dh in starts[:SWEEP_PEER_STARTS]:
        model.x0 = [e1, e2, 1.0 / dh, 0.0]
        t0 = time.perf_counter()
        s = solve_ivp(model.rhs, (0.0, HORIZON), model.x0, method="RK45", rtol=1e-8, atol=1e-10)
        total += time.perf_counter() - t0
        if s.status != 0:
            sys.exit(f"peers: solve_ivp RK45 failed on a sweep start: {s.message}")
    return total / min(len(starts), SWEEP_PEER_STARTS)


def bench_results(path):
    """ensemble_bench's JSON: {name: (cpu seconds per iteration, real seconds, counters)},
    the fastest of the repetitions (--benchmark_repetitions) of each benchmark."""
    with open(path) as f:
        data = json.load(f)
    out = {}
    for b in data["benchmarks"]:
        if b.get("run_type", "iteration") != "iteration":
            continue
        scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
        name = b.get("run_name", b["name"])
        if name not in out or b["real_time"] * scale < out[name][1]:
            out[name] = (b["cpu_time"] * scale, b["real_time"] * scale, b)
    return out


def bench_times(results):
    """comanip's seconds per trajectory by backend and rtol (lanes: per batch / batch size)."""
    times = {}
    for name, (cpu, _, rec) in results.items():
        if name.startswith("trajectory/"):
            head, _, arg = name.rpartition("/rtol_exp:")
            times[(head.split("/")[1], 10.0 ** -int(arg))] = cpu / rec.get("batch", 1)
    return times


SCALAR = ("cvode", "odeint", "dop853")  # comanip simulate --integrator ...
LANES = ("lanes", "lanes_dop853")      # ensemble_bench trajectory/<name>


def lanes_final(results, name, rtol):
    """The lanes' final state at rtol (ensemble_bench counters x_end_0..3)."""
    rec = results[f"trajectory/{name}/rtol_exp:{round(-math.log10(rtol))}"][2]
    return np.array([rec[f"x_end_{k}"] for k in range(4)])


def write_csv(path, header, rows):
    tmp = path + ".partial"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    os.replace(tmp, path)


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    comanip = os.path.join(sys.argv[1], "bin", "comanip")
    results = bench_results(sys.argv[2])
    out_dir = sys.argv[3]
    os.makedirs(out_dir, exist_ok=True)

    meta, _ = comanip_run(comanip, "odeint", 1e-8)
    model = Reduced(meta)
    # Reference: comanip odeint and SciPy DOP853 at rtol 1e-13 must agree first.
    _, ref = comanip_run(comanip, "odeint", 1e-13)
    ref_peer = peer_runs(model, 1e-13)["scipy DOP853"]()
    ref_gap = np.max(np.abs(ref - ref_peer))
    print(f"peers: reference (comanip odeint vs SciPy DOP853 at rtol 1e-13) differ by {ref_gap:.2e}", file=sys.stderr)
    if ref_gap > 1e-9:
        sys.exit("peers: the references disagree: the equations differ")

    times = bench_times(results)
    wp = []
    for rtol in RTOLS:
        finals = {f"comanip {b}": comanip_run(comanip, b, rtol)[1] for b in SCALAR}
        for b in LANES:
            finals[f"comanip {b}"] = lanes_final(results, b, rtol)
        row_times = {f"comanip {b}": times[(b, rtol)] for b in SCALAR + LANES}
        for name, fn in peer_runs(model, rtol).items():
            print(f"peers: {name} at rtol {rtol:g}", file=sys.stderr)
            row_times[name], finals[name] = timed(fn, 1.0 if rtol < 1e-8 else 2.0)
        for name in finals:
            wp.append([name, f"{rtol:g}", f"{np.max(np.abs(finals[name] - ref)):.3e}", f"{row_times[name]:.4e}"])
        if rtol == 1e-8:
            at8 = (finals, row_times)
    write_csv(os.path.join(out_dir, "work-precision.csv"), ["backend", "rtol", "error_max_abs", "seconds"], wp)

    finals, t8 = at8
    rows, bad = [], []
    fastest = min(t8[f"comanip {b}"] for b in SCALAR + LANES)
    for name in finals:
        gap = np.max(np.abs(finals[name] - finals["comanip cvode"]))
        if gap > AGREE:
            bad.append(f"{name}: |x - x_cvode| = {gap:.2e}")
        rows.append([name, f"{t8[name] * 1e6:.1f}", f"{1 / t8[name]:.0f}", f"{t8[name] / fastest:.1f}", f"{gap:.2e}"])
    write_csv(os.path.join(out_dir, "peers.csv"),
              ["backend", "us_per_trajectory", "trajectories_per_s", "ratio_to_comanip_fastest", "final_state_gap"], rows)

    print("| backend | µs / trajectory | trajectories / s | time ÷ comanip's fastest | final-state gap to CVODE |")
    print("|---|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]} |")
    print()
    print("| backend | " + " | ".join(f"rtol {r:g}" for r in RTOLS) + " |  (error of the final state / µs per trajectory)")
    print("|---|" + "---:|" * len(RTOLS))
    for name in finals:
        cells = [f"{float(w[2]):.1e} / {float(w[3]) * 1e6:.0f}" for w in wp if w[0] == name]
        print(f"| {name} | " + " | ".join(cells) + " |")

    # comanip's own figures (seconds per trajectory).
    per = lambda name, real=False: results[name][1 if real else 0] / 1024
    ens = lambda threads, path, dense=0: f"ensemble/threads:{threads}/path:{path}/dense:{dense}/real_time"
    bare = lambda b, dense=0: f"bare/{b}/dense:{dense}/real_time"
    kernel = results["trajectory/lanes/rtol_exp:8"][2].get("label", "?")
    speed = [
        ["sweep engine / bare trajectory (cvode, 1 thread)", f"{per(ens(1, 0)) / per(bare('cvode')):.2f}"],
        ["sweep engine / bare trajectory (odeint, 1 thread)", f"{per(ens(1, 1)) / per(bare('odeint')):.2f}"],
        ["sweep engine / bare trajectory (lanes, 1 thread)", f"{per(ens(1, 2)) / per(bare('lanes')):.2f}"],
        ["sweep engine (lanes) / bare trajectory (odeint, the fastest single trajectory)",
         f"{per(ens(1, 2)) / per(bare('odeint')):.2f}"],
        ["with dt_out 0.05 s (1200 observed samples): sweep engine / bare (odeint, 1 thread)",
         f"{per(ens(1, 1, 1)) / per(bare('odeint', 1)):.2f}"],
        ["with dt_out 0.05 s: sweep engine / bare (lanes, 1 thread)", f"{per(ens(1, 2, 1)) / per(bare('lanes', 1)):.2f}"],
        ["with dt_out 0.05 s: sweep trajectories/s (lanes, 1 thread)", f"{1 / per(ens(1, 2, 1), True):.0f}"],
        ["sweep engine / bare trajectory (lanes_dop853, 1 thread)", f"{per(ens(1, 3)) / per(bare('lanes_dop853')):.2f}"],
        ["with dt_out 0.05 s: sweep engine / bare (lanes_dop853, 1 thread)",
         f"{per(ens(1, 3, 1)) / per(bare('lanes_dop853', 1)):.2f}"],
        ["sweep trajectories/s, lanes_dop853, 1 thread (dt_out 60 s / 0.05 s)",
         f"{1 / per(ens(1, 3), True):.0f} / {1 / per(ens(1, 3, 1), True):.0f}"],
        ["bare trajectories/s on the sweep's starts: odeint / dop853 (1 thread)",
         f"{1 / per(bare('odeint'), True):.0f} / {1 / per(bare('dop853'), True):.0f}"],
        ["sweep trajectories/s, cvode, 1 thread", f"{1 / per(ens(1, 0), True):.0f}"],
        ["sweep trajectories/s, odeint, 1 thread", f"{1 / per(ens(1, 1), True):.0f}"],
        ["sweep trajectories/s, odeint, 2 threads", f"{1 / per(ens(2, 1), True):.0f}"],
        [f"sweep trajectories/s, lanes ({kernel}), 1 thread", f"{1 / per(ens(1, 2), True):.0f}"],
        [f"sweep trajectories/s, lanes ({kernel}), 2 threads", f"{1 / per(ens(2, 2), True):.0f}"],
    ]
    rhs = results["rhs/reduced"][0]
    rhs_lane = results["rhs/lanes"][0] / results["rhs/lanes"][2]["points"]
    for b, r in (("cvode", rhs), ("odeint", rhs), ("dop853", rhs), ("lanes", rhs_lane), ("lanes_dop853", rhs_lane)):
        cpu, _, rec = results[f"trajectory/{b}/rtol_exp:8"]
        cpu /= rec.get("batch", 1)
        limit = rec["rhs_evals"] * r
        speed.append([f"{b} trajectory at rtol 1e-8 / its rhs evaluations alone ({rec['rhs_evals']:.0f} x {r * 1e9:.2f} ns)",
                      f"{cpu / limit:.2f}"])
    # the lanes' arithmetic limit with the event scan: 3 interior event evaluations
    # (each ~ one rhs) in every step the event screen does not prove unneeded
    for b in LANES:
        rec = results[f"trajectory/{b}/rtol_exp:8"][2]
        scanned = rec["steps"] - rec["scans_skipped"]
        with_scan = (rec["rhs_evals"] + 3 * scanned) * rhs_lane
        speed.append([f"{b}: steps whose interior event points the screen skipped", f"{rec['scans_skipped']:.0f} of {rec['steps']:.0f}"])
        if rec.get("dense_skipped", 0):
            speed.append([f"{b}: steps whose 3 dense-output stages were not needed", f"{rec['dense_skipped']:.0f} of {rec['steps']:.0f}"])
        speed.append([f"{b}: (rhs + 3 scan points in {scanned:.0f} steps) x rhs/lanes, us", f"{with_scan * 1e6:.1f}"])
        speed.append([f"{b} trajectory / that limit", f"{times[(b, 1e-8)] / with_scan:.2f}"])
        for peer in ("scipy RK45", "scipy DOP853", "scipy LSODA", "scipy odeint"):
            speed.append([f"{peer} / comanip {b}", f"{t8[peer] / t8[f'comanip {b}']:.0f}"])
        speed.append([f"RK45 at the {b} rhs-only limit (max ratio with {rec['rhs_evals']:.0f} rhs)",
                      f"{t8['scipy RK45'] / (rec['rhs_evals'] * rhs_lane):.0f}"])
    write_csv(os.path.join(out_dir, "speed.csv"), ["figure", "value"], speed)

    # the sweep a user runs, whole process, against SciPy RK45 on the same starts
    per, meta, starts = sweep_runs(comanip, out_dir)
    rk45 = sweep_peer(meta, starts)
    sweep = [["comanip roa, default output grid: us per trajectory (whole process, 1 thread)", f"{per['default'] * 1e6:.2f}"],
             ["comanip roa, dt_out = 60 s: us per trajectory", f"{per['dt_out=60'] * 1e6:.2f}"],
             ["default / dt_out = 60 s", f"{per['default'] / per['dt_out=60']:.3f}"],
             [f"scipy RK45 on the first {SWEEP_PEER_STARTS} starts: ms per trajectory", f"{rk45 * 1e3:.2f}"],
             ["scipy RK45 / comanip roa (default)", f"{rk45 / per['default']:.0f}"],
             ["scipy RK45 / comanip roa (dt_out = 60 s)", f"{rk45 / per['dt_out=60']:.0f}"]]
    write_csv(os.path.join(out_dir, "sweep.csv"), ["figure", "value"], sweep)
    speed += sweep
    print()
    print("| comanip | value |")
    print("|---|---:|")
    for r in speed:
        print(f"| {r[0]} | {r[1]} |")
    if bad:
        sys.exit("peers: final states disagree: " + "; ".join(bad))


if __name__ == "__main__":
    main()
