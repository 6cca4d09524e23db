#!/usr/bin/env python
"""RK4 throughput of the train kernel against the 24-DOF kernel it replaced, before and after in one run.

The 24-DOF kernel (``herringbone.kernels.gear_rk4``, deleted from the tree with the rest of the
24-DOF model) runs from a temporary git worktree of commit ``--before`` (58ebd0d, the last commit
with it), in a subprocess of the same interpreter with ``PYTHONPATH=<worktree>/src``; the worktree
is removed afterwards, also after an error or Ctrl-C. Without a git checkout or that commit, the
script says so and measures the train kernel alone.

Measured, over the same ``--points``-point frequency sweep (``excitation.frequency_ratio`` spread
over ``--sweep``) from the static equilibrium, ``--periods`` periods of ``--steps-per-period`` RK4
steps per timing:

* before: the flat ``paper`` configuration through the 24-DOF kernel (``GearBatch.advance``);
* after: the same configuration through the train kernel (``TrainBatch.advance``);
* after: the ``two-stage`` preset (50 DOF, 4 helices, 6 bearings) through the train kernel;
* after: the ``planetary`` preset (23 DOF: a herringbone stage with three planets, 12 helices and 6 planet
  bearing elements) through the train kernel, compared with the paper preset per degree of freedom
  (point-steps per second times DOFs; issue 15's target: >= 0.5).

The timings are interleaved (before, paper, two-stage, planetary, before, ...) ``--repeats`` times, so that
the load of a shared machine affects every case alike; printed are the machine, the load
(``uptime``) before and after, the inputs, the best and the median point-steps per second of each
case by the wall clock and per second of process CPU time, the first call of each (compilation or
numba's cache, excluded), the ratios after / before, two-stage / paper and planetary / paper per DOF,
and how closely the two kernels' final states agree (the multiset of each point's state values, since
the two order the DOFs differently).
Run from the repository root::

    .venv/bin/python benchmarks/bench_train.py [--points 256] [--periods 40] [--repeats 5] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from bench_rk4 import machine_info  # noqa: E402

BEFORE_COMMIT = "58ebd0d"

#: The "before" side: run by the interpreter of this script with PYTHONPATH=<worktree>/src, so that it
#: imports the package of the old commit. Arguments: the worktree's src folder, a JSON of the inputs.
#: Protocol: one JSON line when ready; then per line on stdin "run" -> {"wall_s", "cpu_s"},
#: "state N" -> {"state": the state after N steps (48, P) as nested lists}, "quit".
_BEFORE_WORKER = r'''
import json, signal, sys, time
import numpy as np
signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops this worker (Ctrl-C reaches both)
src, inputs = sys.argv[1], json.loads(sys.argv[2])
import herringbone
if not herringbone.__file__.startswith(src):
    print(json.dumps({"error": f"imported herringbone from {herringbone.__file__}, not from {src}"}), flush=True)
    sys.exit(1)
from herringbone.config import load_config, with_values
from herringbone.model.assembly import build_model
from herringbone.model.nondim import nondimensionalise
from herringbone.systems.gear import gear_batch
from herringbone.systems.statics import static_equilibrium

base = load_config("paper")
batch = gear_batch([with_values(base, {"excitation.frequency_ratio": float(w)}) for w in inputs["omegas"]])
q = static_equilibrium(nondimensionalise(build_model(base))).q
y0 = np.concatenate([q, np.zeros_like(q)])
P, spp, steps = batch.size, inputs["steps_per_period"], inputs["steps"]
Y0 = np.ascontiguousarray(np.tile(y0[:, None], (1, P)))
out = np.empty((0, Y0.shape[0], P))
last = {}

def run(n):
    y = Y0.copy()
    div = np.full(P, -1, dtype=np.int64)
    t0, c0 = time.perf_counter(), time.process_time()
    batch.advance(y, 0, n, spp, out, 0, spp, div)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if np.any(div >= 0):
        raise RuntimeError("a benchmark point diverged")
    last["y"] = y
    return wall, cpu

first = run(2)[0]
import numba
print(json.dumps({"ready": True, "first_call_s": first, "size": P, "package": herringbone.__file__,
                  "numba_threads": numba.get_num_threads()}), flush=True)
for line in sys.stdin:
    cmd = line.strip()
    if cmd == "run":
        wall, cpu = run(steps)
        print(json.dumps({"wall_s": wall, "cpu_s": cpu}), flush=True)
    elif cmd.startswith("state "):
        run(int(cmd.split()[1]))
        print(json.dumps({"state": last["y"].tolist()}), flush=True)
    else:
        break
'''


def _git(root: str | Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True)


def _repo_root() -> Path | None:
    try:
        r = _git(Path(__file__).resolve().parent, "rev-parse", "--show-toplevel")
    except OSError:  # no git
        return None
    return Path(r.stdout.strip()) if r.returncode == 0 else None


class BeforeSide:
    """The 24-DOF kernel of ``commit`` in a subprocess, run from a temporary git worktree.

    :meth:`start` creates the worktree and starts the worker (which builds the batch and compiles
    the kernel); :meth:`wait_ready` waits for it. :meth:`close` stops the worker (asks it to quit,
    or kills it at once after an error or an interrupt) and removes the worktree.
    """

    def __init__(self, root: Path, commit: str, inputs: dict, env: dict):
        self.root, self.commit, self.inputs, self.env = root, commit, inputs, env
        self.tmp = self.proc = None
        self.info: dict = {}

    def start(self) -> "BeforeSide":
        self.tmp = Path(tempfile.mkdtemp(prefix=f"herringbone-{self.commit}-"))
        try:
            r = _git(self.root, "worktree", "add", "--detach", str(self.tmp), self.commit)
            if r.returncode:
                raise RuntimeError(f"git worktree add {self.commit} failed: {r.stderr.strip()}")
            src = self.tmp / "src"
            env = {**self.env, "PYTHONPATH": str(src)}
            self.proc = subprocess.Popen([sys.executable, "-c", _BEFORE_WORKER, str(src), json.dumps(self.inputs)],
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env,
                                         cwd=str(self.tmp))
        except BaseException:
            self.close(graceful=False)
            raise
        return self

    def _read(self) -> dict:
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the 24-DOF worker (commit {self.commit}) exited with status {self.proc.wait()}")
        msg = json.loads(line)
        if "error" in msg:
            raise RuntimeError(f"the 24-DOF worker: {msg['error']}")
        return msg

    def wait_ready(self) -> dict:
        t0 = time.perf_counter()
        self.info = self._read()
        self.info["waited_s"] = time.perf_counter() - t0
        return self.info

    def request(self, cmd: str) -> dict:
        self.proc.stdin.write(cmd + "\n")
        self.proc.stdin.flush()
        return self._read()

    def close(self, graceful: bool = True) -> None:
        if self.proc is not None:
            try:
                if not graceful:
                    raise OSError
                self.proc.stdin.write("quit\n")
                self.proc.stdin.close()
                self.proc.wait(timeout=10)
            except (OSError, ValueError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait()
        if self.tmp is not None:
            _git(self.root, "worktree", "remove", "--force", str(self.tmp))
            shutil.rmtree(self.tmp, ignore_errors=True)
            _git(self.root, "worktree", "prune")
        self.proc = self.tmp = None


def _train_case(name: str, omegas: np.ndarray, steps: int, spp: int) -> dict:
    """A runner of ``steps`` RK4 steps of preset ``name`` at each frequency ratio of ``omegas``, and its first call."""
    from herringbone.config.run import load_run
    from herringbone.systems.train_batch import train_batch
    from herringbone.systems.train_statics import static_equilibrium

    run_cfg = load_run(name)
    specs = [run_cfg.with_values({"excitation.frequency_ratio": float(w)}).spec() for w in omegas]
    batch = train_batch(specs)
    y0 = static_equilibrium(specs[0]).state
    P = batch.size
    Y0 = np.ascontiguousarray(np.tile(y0[:, None], (1, P)))
    out = np.empty((0, Y0.shape[0], P))

    def run(n=steps):
        y = Y0.copy()
        div = np.full(P, -1, dtype=np.int64)
        t0, c0 = time.perf_counter(), time.process_time()
        batch.advance(y, 0, n, spp, out, 0, spp, div)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        if np.any(div >= 0):
            raise RuntimeError(f"a benchmark point of '{name}' diverged")
        return {"wall_s": wall, "cpu_s": cpu, "y": y}

    t0 = time.perf_counter()
    run(2)
    return {"size": P, "n_dof": specs[0].n_dof, "run": run, "first_call_s": time.perf_counter() - t0}


def _uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "load average: " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def _summary(P: int, steps: int, times: list[dict]) -> dict:
    wall = [t["wall_s"] for t in times]
    cpu = [t["cpu_s"] for t in times]
    rate = P * steps
    return {"times": times, "best_s": min(wall), "median_s": statistics.median(wall),
            "point_steps_per_s": rate / min(wall), "median_point_steps_per_s": rate / statistics.median(wall),
            "point_steps_per_cpu_s": rate / min(cpu), "median_point_steps_per_cpu_s": rate / statistics.median(cpu)}


def _state_agreement(old: np.ndarray, new: np.ndarray) -> float:
    """max over points of |sorted old state - sorted new state| / max |state| (invariant to the DOF order)."""
    a, b = np.sort(old, axis=0), np.sort(new, axis=0)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _measure(before: BeforeSide | None, omegas: np.ndarray, steps: int, args) -> tuple[dict, dict, float | None]:
    """Cases by key, their interleaved timings, and the agreement of the two kernels' states (or None)."""
    spp = args.steps_per_period
    if before is not None:
        before.start()  # the worker compiles the old kernel while this process prepares its own
    cases = {"paper": _train_case("paper", omegas, steps, spp),
             "two-stage": _train_case("two-stage", omegas, steps, spp),
             "planetary": _train_case("planetary", omegas, steps, spp)}
    if before is not None:
        ready = before.wait_ready()
        print(f"before: package {ready['package']}, numba threads {ready['numba_threads']}")
        cases = {"before": {"size": ready["size"], "n_dof": 24, "first_call_s": ready["first_call_s"],
                            "run": lambda: before.request("run")}, **cases}
    # interleaved (before, paper, two-stage, before, ...), so that a change of the machine's load affects all alike
    times = {k: [] for k in cases}
    for _ in range(args.repeats):
        for k, case in cases.items():
            t = case["run"]()
            times[k].append({"wall_s": t["wall_s"], "cpu_s": t["cpu_s"]})
    agree = None
    if before is not None:
        old_state = np.asarray(before.request(f"state {args.check_steps}")["state"])
        agree = _state_agreement(old_state, cases["paper"]["run"](args.check_steps)["y"])
    return cases, times, agree


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--points", type=int, default=256, help="points of the frequency sweep (default 256)")
    ap.add_argument("--steps-per-period", type=int, default=256, help="RK4 steps per excitation period (default 256)")
    ap.add_argument("--periods", type=int, default=40, help="excitation periods per timing (default 40)")
    ap.add_argument("--sweep", type=float, nargs=2, default=(0.5, 2.5), metavar=("LO", "HI"),
                    help="frequency_ratio range (default 0.5 2.5)")
    ap.add_argument("--repeats", type=int, default=5, help="interleaved timings per case (default 5)")
    ap.add_argument("--check-steps", type=int, default=1000,
                    help="steps after which the final states of both kernels are compared (default 1000)")
    ap.add_argument("--threads", type=int, help="numba threads of both sides (default numba's: "
                                                "NUMBA_NUM_THREADS or the number of CPUs)")
    ap.add_argument("--before", default=BEFORE_COMMIT, metavar="COMMIT",
                    help=f"commit with the 24-DOF kernel (default {BEFORE_COMMIT})")
    ap.add_argument("--no-before", action="store_true", help="measure the train kernel alone")
    ap.add_argument("--json", metavar="PATH", help="also write the numbers to this JSON file")
    args = ap.parse_args(argv)
    if args.threads is not None:
        os.environ["NUMBA_NUM_THREADS"] = str(args.threads)  # before numba is imported
    # a SIGTERM ends the run like Ctrl-C, so that the worker and the worktree are cleaned up
    signal.signal(signal.SIGTERM, signal.default_int_handler)

    info = {"machine": machine_info(), "inputs": {k: v for k, v in vars(args).items() if k != "json"}}
    info["uptime_start"] = _uptime()
    print("machine:", json.dumps(info["machine"]))
    print("inputs: ", json.dumps(info["inputs"]))
    print("uptime: ", info["uptime_start"])
    omegas = np.linspace(args.sweep[0], args.sweep[1], args.points)
    spp = args.steps_per_period
    steps = args.periods * spp

    before = None
    if not args.no_before:
        root = _repo_root()
        if root is None:
            print(f"no 'before' measurement: {Path(__file__).resolve().parent} is not in a git checkout "
                  "(or git is missing); measuring the train kernel alone")
        elif _git(root, "cat-file", "-e", f"{args.before}^{{commit}}").returncode:
            print(f"no 'before' measurement: commit {args.before} is not in the repository at {root}; "
                  "measuring the train kernel alone")
        else:
            env = {**os.environ, "NUMBA_NUM_THREADS": str(info["machine"]["numba_threads"])}
            before = BeforeSide(root, args.before, {"omegas": omegas.tolist(), "steps_per_period": spp,
                                                    "steps": steps}, env)
    info["before_commit"] = args.before if before is not None else None

    labels = {"before": f"24-DOF kernel ({args.before}), paper",
              "paper": "train kernel, paper", "two-stage": "train kernel, two-stage",
              "planetary": "train kernel, planetary (3 planets)"}
    try:
        cases, times, agree = _measure(before, omegas, steps, args)
    except BaseException:  # an error or Ctrl-C: stop the worker at once; the worktree goes either way
        if before is not None:
            before.close(graceful=False)
        raise
    if before is not None:
        before.close()
    info["uptime_end"] = _uptime()

    results = {}
    print("\nM point-steps per second of wall time (best, median of the repeats) and per second of the process's CPU")
    print("time (all threads: about half the wall-clock rate with 2 threads on 2 idle cores)")
    print(f"{'case':38s} {'best':>9s} {'median':>9s} {'best/CPU-s':>11s} {'first call':>11s}")
    for k, case in cases.items():
        r = results[k] = {"label": labels[k], "points": case["size"], "n_dof": case["n_dof"],
                          "first_call_s": case["first_call_s"], **_summary(case["size"], steps, times[k])}
        print(f"{labels[k]:38s} {r['point_steps_per_s'] / 1e6:9.2f} {r['median_point_steps_per_s'] / 1e6:9.2f} "
              f"{r['point_steps_per_cpu_s'] / 1e6:11.2f} {r['first_call_s']:10.1f}s")
    ratios = {}
    if "before" in results:
        b, a = results["before"], results["paper"]
        ratios = {"paper_train_over_before_best": a["point_steps_per_s"] / b["point_steps_per_s"],
                  "paper_train_over_before_median": a["median_point_steps_per_s"] / b["median_point_steps_per_s"],
                  "paper_train_over_before_cpu": a["point_steps_per_cpu_s"] / b["point_steps_per_cpu_s"]}
        print(f"\nratio new / old on the paper configuration: {ratios['paper_train_over_before_best']:.3f} (best), "
              f"{ratios['paper_train_over_before_median']:.3f} (median), "
              f"{ratios['paper_train_over_before_cpu']:.3f} (per CPU second); issue 9: >= 1")
        print(f"states after {args.check_steps} steps, 24-DOF vs train kernel: max |difference| / max |state| = "
              f"{agree:.1e} (each point's state values sorted: the kernels order the DOFs differently)")
    ratios["two_stage_over_paper_train_best"] = (results["two-stage"]["point_steps_per_s"]
                                                 / results["paper"]["point_steps_per_s"])
    print(f"ratio two-stage / paper, train kernel: {ratios['two_stage_over_paper_train_best']:.3f} (best; "
          f"{results['two-stage']['n_dof']} DOF against {results['paper']['n_dof']})")
    pl, pa = results["planetary"], results["paper"]
    ratios["planetary_over_paper_per_dof_best"] = ((pl["point_steps_per_s"] * pl["n_dof"])
                                                   / (pa["point_steps_per_s"] * pa["n_dof"]))
    print(f"ratio planetary / paper per DOF (point-steps/s x DOFs), train kernel: "
          f"{ratios['planetary_over_paper_per_dof_best']:.3f} (best; {pl['n_dof']} DOF against {pa['n_dof']}; "
          "issue 15: >= 0.5)")
    print("uptime: ", info["uptime_end"])
    info.update(results=results, ratios=ratios, final_state_agreement=agree)
    if args.json:
        Path(args.json).write_text(json.dumps(info, indent=1))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except KeyboardInterrupt:
        print("interrupted (the 24-DOF worker is stopped and its worktree removed)", file=sys.stderr)
        raise SystemExit(130) from None
