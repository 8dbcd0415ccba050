"""Shared by the module's tests (run by ctest: PYTHONPATH=BUILD/python, COMANIP_BINARY=the CLI)."""
import os
import subprocess

import pytest

BINARY = os.environ.get("COMANIP_BINARY", "comanip")


def run_cli(args, cwd):
    """Runs `comanip ARGS` in cwd; returns (exit status, stdout, stderr). Without
    the interpreter's LD_PRELOAD (the asan preset's runtime: the CLI links its own)."""
    env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
    p = subprocess.run([BINARY, *args], cwd=cwd, capture_output=True, text=True, env=env)
    return p.returncode, p.stdout, p.stderr


def read_csv(path):
    """(metadata dict, header list, rows as lists of strings) of a comanip CSV."""
    meta, header, rows = {}, None, []
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if line.startswith("# "):
                k, _, v = line[2:].partition(": ")
                meta[k] = v
            elif header is None:
                header = line.split(",")
            else:
                rows.append(line.split(","))
    return meta, header, rows


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path
