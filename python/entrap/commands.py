"""`entrap sweep` and `entrap tune` from Python: the command itself runs
(the same options, the same bytes on disk), and its folder is read back
(entrap.data). The `entrap` program is found as `ENTRAP_BIN`, beside the
package (a pip install puts it in entrap/bin), in the build tree next to the
module, under the prefix of a `cmake --install`, or on PATH.
"""

import json
import os
import shutil
import subprocess
import sys

from .data import read_sweep, read_tune

__all__ = ["entrap_program", "sweep", "tune"]


def entrap_program():
    """The path of the `entrap` program this package runs."""
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [os.environ.get("ENTRAP_BIN", ""),
                  os.path.join(here, "bin", "entrap"),                     # pip install
                  os.path.join(here, "..", "..", "entrap"),                # the build tree (build/python/entrap)
                  os.path.join(here, "..", "..", "..", "..", "bin", "entrap")]  # cmake --install (PREFIX/lib/pythonX.Y/site-packages)
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return os.path.normpath(c)
    found = shutil.which("entrap")
    if found:
        return found
    raise FileNotFoundError("the entrap program is not found (beside the package, in the build tree, or on PATH); set ENTRAP_BIN")


def _sets(set):
    # Values as JSON (which is YAML), as load(set=...) writes them; text as given.
    return [a for key, value in (set or {}).items() for a in ("--set", "%s=%s" % (key, value if isinstance(value, str) else json.dumps(value)))]


def _run(args, quiet):
    """Runs the command; its first error line as a ScenarioError (exit 2) or
    a RuntimeError (other failures); its output otherwise (printed unless
    quiet, with its warnings)."""
    from ._entrap import ScenarioError

    done = subprocess.run([entrap_program()] + args, capture_output=True, text=True)
    if not quiet:
        print(done.stdout, end="")
        print(done.stderr, end="", file=sys.stderr)
    if done.returncode != 0:
        line = next((l for l in done.stderr.splitlines() if l.startswith("entrap: ") and "warning" not in l),
                    done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "failed")
        line = line[len("entrap: "):] if line.startswith("entrap: ") else line
        if done.returncode == 2:
            raise ScenarioError(line)
        raise RuntimeError("entrap %s: %s (exit status %d)" % (args[0], line, done.returncode))
    return done.stdout


def _common(scenario, controllers, seeds, first_seed, steps, set, overlays, threads, out, resume):
    a = [os.fspath(scenario)]
    if controllers is not None:
        a += ["--controllers", controllers if isinstance(controllers, str) else ",".join(controllers)]
    a += ["--seeds", str(int(seeds)), "--first-seed", str(int(first_seed)), "--threads", str(int(threads))]
    if steps is not None:
        a += ["--steps", str(int(steps))]
    a += _sets(set)
    for o in overlays or ():
        a += ["--overlay", os.fspath(o)]
    if out is not None:
        a += ["--out", os.fspath(out)]
    if resume is not None:
        a = ["--resume", os.fspath(resume), "--threads", str(int(threads))]
    return a


def sweep(scenario="paper-two-targets", vary=None, controllers=("agent", "grn"), seeds=20, first_seed=1, steps=None, set=None,
          overlays=None, zip=False, threads=0, out=None, resume=None, quiet=True):
    """`entrap sweep`: every point of the grid of `vary` ({key: [values]},
    the first key varying slowest; zip=True takes the lists together), for
    every controller over seeds first_seed .. first_seed + seeds - 1. Writes
    the folder `out` (default runs/sweep-NAME) and returns read_sweep() of it.
    resume=DIR continues an interrupted sweep there (the other options are
    the folder's)."""
    if resume is None and not vary:
        from ._entrap import ScenarioError
        raise ScenarioError("vary: give at least one key and its values, e.g. vary={'agents.count': [6, 12]}")
    a = ["sweep"] + _common(scenario, controllers, seeds, first_seed, steps, set, overlays, threads, out, resume)
    if resume is None:
        for key, values in vary.items():
            a += ["--vary", "%s=%s" % (key, ",".join(str(v) for v in values))]
        if zip:
            a.append("--zip")
    output = _run(a, quiet)
    result = read_sweep(_written(output))
    result.output = output
    return result


def _written(output):
    """The folder a command wrote, from its line "wrote DIR/ (...)"."""
    for line in output.splitlines():
        if line.startswith("wrote "):
            return line[len("wrote "):].split("/ (")[0]
    raise RuntimeError("entrap did not say which folder it wrote:\n" + output)


def tune(scenario="paper-two-targets", params=None, minimize=(), maximize=(), constraints=(), never=(), controller=None,
         seeds=20, first_seed=1, steps=None, set=None, overlays=None, budget=200, algorithm=None, population=None, seed=1,
         holdout=100, holdout_first_seed=1001, threads=0, out=None, resume=None, quiet=True, scenes=(), across="mean"):
    """`entrap tune`: the keys of `params` ({key: "LO:HI[:log][:int]"} or
    {key: (lo, hi)}) searched to minimise or maximise the objectives
    ("mean(first_step_all_targets_entrapped_at_once)", ...) under the
    constraints, `budget` evaluations of `seeds` seeds each, then checked on
    `holdout` held-out seeds. Writes the folder `out` (default
    runs/tune-NAME-CONTROLLER) and returns read_tune() of it (its `best` is
    best.yaml, for overlays=[...]). `scenes`: more scenarios the objectives
    and constraints are measured on too, combined `across` them ("mean" or
    "worst"). resume=DIR continues there."""
    if resume is None and not params:
        from ._entrap import ScenarioError
        raise ScenarioError("params: give at least one key and its bounds, e.g. params={'controller.agent.v_f': '0.5:2'}")
    a = ["tune"] + _common(scenario, None, seeds, first_seed, steps, set, overlays, threads, out, resume)
    a += ["--budget", str(int(budget))]
    if resume is None:
        for key, bounds in params.items():
            text = bounds if isinstance(bounds, str) else ":".join(str(b) for b in bounds)
            a += ["--param", "%s=%s" % (key, text)]
        for flag, items in (("--minimize", minimize), ("--maximize", maximize), ("--constraint", constraints), ("--never", never)):
            for item in ([items] if isinstance(items, str) else items):
                a += [flag, item]
        if controller is not None:
            a += ["--controller", controller]
        for s in ([scenes] if isinstance(scenes, str) else scenes):
            a += ["--scene", os.fspath(s)]
        if scenes:
            a += ["--across", across]
        if algorithm is not None:
            a += ["--algorithm", algorithm]
        if population is not None:
            a += ["--population", str(int(population))]
        a += ["--seed", str(int(seed)), "--holdout", str(int(holdout)), "--holdout-first-seed", str(int(holdout_first_seed))]
    output = _run(a, quiet)
    result = read_tune(_written(output))
    result.output = output
    return result
