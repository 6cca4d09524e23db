"""Benchmark: ``herringbone study paper`` (issue 13's target: under 60 s at full fidelity, peak memory under 1 GiB).

Runs the study command of this tree, and of commit ``--before`` (from a temporary ``git worktree add --detach``,
removed afterwards, also after an error or Ctrl-C), each in its own process with ``--no-cache`` into a temporary
folder, interleaved ``--repeats`` times (before, after, before, ...). Each side first runs the study once at
``--fidelity tiny`` (the same kernels: it loads or compiles them, so that the timed runs measure the study, not
numba's first compile). Prints the machine, the inputs, the wall time, the CPU time (user + system, the process
and its children) and the peak resident memory of every run: the largest single process's (``os.wait4``) and
the largest sum over the study's process and its children (the figure worker), sampled from ``/proc`` every
0.1 s; the best of each side and the ratio after / before. Without git or the commit it measures this tree alone (``--before ''`` does that on purpose).

Run: ``.venv/bin/python benchmarks/bench_study.py [--before COMMIT] [--repeats 1] [--fidelity full]``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path

from bench_bifurcation import machine

ROOT = Path(__file__).resolve().parent.parent
CLI = "from herringbone.cli import app; app()"


def _uptime() -> str:
    """The load averages over 1, 5 and 15 minutes."""
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "unknown"


@contextmanager
def worktree(commit: str):
    """A temporary detached worktree of ``commit``; its path, or None without git or the commit."""
    if not commit:
        yield None
        return
    tmp = Path(tempfile.mkdtemp(prefix="bench-study-"))
    r = subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tmp / "wt"), commit],
                       capture_output=True, text=True)
    if r.returncode != 0:
        print(f"no baseline: git worktree add {commit} failed: {r.stderr.strip()}", file=sys.stderr)
        shutil.rmtree(tmp, ignore_errors=True)
        yield None
        return
    try:
        yield tmp / "wt"
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tmp / "wt")], capture_output=True)
        subprocess.run(["git", "-C", str(ROOT), "worktree", "prune"], capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)


def _tree_rss_mib(pid: int) -> float:
    """Resident memory of process ``pid`` and its children (one level, as the study's figure worker), MiB."""
    total = 0
    pids = [pid]
    try:
        pids += [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        pass
    for p in pids:
        try:
            for line in Path(f"/proc/{p}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1])
        except OSError:
            pass
    return total / 1024


class _TreeSampler(threading.Thread):
    """The peak of :func:`_tree_rss_mib` of ``pid`` while it runs (every ``interval`` s)."""

    def __init__(self, pid: int, interval: float = 0.1):
        super().__init__(daemon=True)
        self.pid, self.interval, self.peak, self.stop = pid, interval, 0.0, threading.Event()

    def run(self) -> None:
        while not self.stop.wait(self.interval):
            self.peak = max(self.peak, _tree_rss_mib(self.pid))


def run_study(src: Path, fidelity: str) -> dict:
    """One ``study paper --no-cache`` of the package in ``src``; wall, CPU seconds and peak RSS of the process."""
    out = Path(tempfile.mkdtemp(prefix="bench-study-out-"))
    env = {**os.environ, "PYTHONPATH": str(src), "MPLBACKEND": "Agg"}
    cmd = [sys.executable, "-c", CLI, "study", "paper", "-o", str(out), "--no-cache", "--fidelity", fidelity]
    try:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        sampler = _TreeSampler(proc.pid)
        sampler.start()
        _, status, usage = os.wait4(proc.pid, 0)
        sampler.stop.set()
        sampler.join()
        wall = time.perf_counter() - t0
        err = proc.stderr.read().decode(errors="replace")
        proc.stderr.close()
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode != 0:
            raise RuntimeError(f"the study of {src} failed (exit {proc.returncode}):\n{err[-2000:]}")
        return {"wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime, "peak_rss_mib": usage.ru_maxrss / 1024,
                "peak_tree_rss_mib": sampler.peak}
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--before", default="6b68c12", help="baseline commit ('' for none; default: version 0.6.0)")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--fidelity", default="full", choices=("full", "quick", "tiny"))
    ap.add_argument("--json")
    args = ap.parse_args()
    info = {"machine": machine(), "inputs": vars(args), "load_before": _uptime(), "runs": []}
    print("machine:", json.dumps(info["machine"]))
    print("inputs: ", json.dumps(info["inputs"]))
    print("load average before:", info["load_before"])
    with worktree(args.before) as wt:
        sides = {"after": ROOT / "src"} | ({"before": wt / "src"} if wt is not None else {})
        for name, src in sides.items():
            print(f"warm-up ({name}, fidelity tiny): {run_study(src, 'tiny')['wall_s']:.1f} s", flush=True)
        order = [s for _ in range(args.repeats) for s in sorted(sides)]  # after, before, after, ...
        for name in order:
            r = {"side": name, **run_study(sides[name], args.fidelity)}
            info["runs"].append(r)
            print(f"{name:6s}: {r['wall_s']:.1f} s wall, {r['cpu_s']:.1f} s CPU, peak RSS {r['peak_rss_mib']:.0f} MiB "
                  f"(one process), {r['peak_tree_rss_mib']:.0f} MiB (with its children, sampled)", flush=True)
    best = {s: min(r["wall_s"] for r in info["runs"] if r["side"] == s) for s in sides}
    info["best_wall_s"] = best
    info["load_after"] = _uptime()
    print("best wall:", ", ".join(f"{s} {t:.1f} s" for s, t in best.items()))
    if "before" in best:
        info["after_over_before"] = best["after"] / best["before"]
        print(f"after / before (wall): {info['after_over_before']:.3f}")
    print("load average after:", info["load_after"])
    if args.json:
        Path(args.json).write_text(json.dumps(info, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
