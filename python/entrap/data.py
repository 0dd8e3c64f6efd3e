"""Reading what entrap writes, in the shapes Python users analyse.

`read_run`, `read_compare`, `read_sweep` and `read_tune` read a folder that
`entrap run`, `compare`, `sweep` or `tune` (or the same functions of this
package) wrote. Tables come as pandas DataFrames when pandas is importable
(Debian: python3-pandas), else as `Table`s: a dict of numpy arrays, one per
column, with `to_pandas()` for later. JSON files come as dicts. Numbers in
the CSVs are read back as the exact doubles entrap wrote; an empty cell
(an indicator a run never reached, "never" in the JSON) is NaN.
"""

import csv
import json
import os
from types import SimpleNamespace

import numpy as np

_pd = False  # pandas, imported when first needed (it takes a while); None: not importable


def _pandas():
    global _pd
    if _pd is False:
        try:  # pandas is optional: numpy arrays without it
            import pandas
            _pd = pandas
        except ImportError:  # pragma: no cover - depends on the machine
            _pd = None
    return _pd

__all__ = ["Table", "has_pandas", "read_compare", "read_run", "read_sweep", "read_table", "read_tune"]


def has_pandas():
    """Whether the readers return pandas DataFrames (pandas importable)."""
    return _pandas() is not None


class Table(dict):
    """Columns by name, each a numpy array (float where every cell is a
    number or empty, else str): what a reader returns without pandas."""

    @property
    def columns(self):
        return list(self.keys())

    def __len__(self):  # rows, as a DataFrame's len()
        return len(next(iter(self.values()))) if dict.__len__(self) else 0

    def to_pandas(self):
        """The same table as a pandas DataFrame (needs pandas)."""
        if _pandas() is None:
            raise ImportError("to_pandas needs pandas (Debian: apt-get install python3-pandas; a venv: pip install pandas)")
        return _pd.DataFrame({k: v for k, v in self.items()})


def _column(cells):
    try:
        return np.array([float(c) if c != "" else np.nan for c in cells], dtype=float)
    except ValueError:
        return np.array(cells, dtype=str)


def read_table(path):
    """One CSV that entrap wrote, as a DataFrame (or a Table without pandas).
    A last line cut short by a kill is dropped, as entrap's own readers do."""
    path = os.fspath(path)
    with open(path, newline="") as f:
        text = f.read()
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    rows = list(csv.reader(text.splitlines()))
    if not rows:
        raise ValueError("%s: empty (not a table entrap wrote)" % path)
    header, body = rows[0], [r for r in rows[1:] if r]
    for i, r in enumerate(body):
        if len(r) != len(header):
            raise ValueError("%s:%d: %d cells where the header has %d" % (path, i + 2, len(r), len(header)))
    table = Table((h, _column([r[k] for r in body])) for k, h in enumerate(header))
    return table.to_pandas() if has_pandas() else table


def _json(path):
    with open(path) as f:
        try:
            return json.load(f)
        except json.JSONDecodeError as e:
            raise ValueError("%s: not valid JSON: %s" % (path, e)) from None


def _folder(path, marker, what, command):
    path = os.fspath(path)
    if not os.path.isdir(path):
        raise ValueError("%s: not a folder" % path)
    if not os.path.exists(os.path.join(path, marker)):
        raise ValueError("%s: not %s folder (no %s; `%s` writes one)" % (path, what, marker, command))
    return path


def _tables(path, names):
    out = {}
    for key, name in names.items():
        p = os.path.join(path, name)
        out[key] = read_table(p) if os.path.exists(p) else None
    return out


def read_run(path):
    """A run folder: `run` (run.json: seed, hash, counters, the resolved
    scenario), `metrics` (metrics.json), `steps` (metrics.csv: one row per
    step the indicators saw) and `trace` (trace.csv: one row per agent and
    target per step; None when the run was written with --no-trace)."""
    path = _folder(path, "run.json", "a run", "entrap run")
    return SimpleNamespace(path=path, run=_json(os.path.join(path, "run.json")),
                           metrics=_json(os.path.join(path, "metrics.json")),
                           **_tables(path, {"steps": "metrics.csv", "trace": "trace.csv"}))


def read_compare(path):
    """A compare folder: `summary` (compare.json), `runs` (one row per
    controller and seed), `aggregate` (per indicator and controller: mean,
    median, 95 % interval) and `tests` (Mann-Whitney between controllers)."""
    path = _folder(path, "compare.json", "a compare", "entrap compare")
    return SimpleNamespace(path=path, summary=_json(os.path.join(path, "compare.json")),
                           **_tables(path, {"runs": "runs.csv", "aggregate": "aggregate.csv", "tests": "tests.csv"}))


def read_sweep(path):
    """A sweep folder: `options` (sweep.json's), and `runs`, `aggregate` and
    `tests` as a compare's, with one column per varied key first."""
    path = _folder(path, "sweep.json", "a sweep", "entrap sweep")
    if not os.path.exists(os.path.join(path, "runs.csv")):
        raise ValueError("%s: the sweep did not finish (no runs.csv; `entrap sweep --resume %s` finishes it)" % (path, path))
    return SimpleNamespace(path=path, options=_json(os.path.join(path, "sweep.json"))["options"],
                           **_tables(path, {"runs": "runs.csv", "aggregate": "aggregate.csv", "tests": "tests.csv"}))


def read_tune(path):
    """A tuning folder: `options` (tune.json's), `result` (result.json: the
    best, the held-out check; None before it finished), `best` (best.yaml's
    text, for --overlay; None without one), and the tables `evaluations`,
    `runs`, `pareto`, `holdout` and `holdout_runs` (None when not written)."""
    path = _folder(path, "tune.json", "a tuning", "entrap tune")
    result = os.path.join(path, "result.json")
    best = os.path.join(path, "best.yaml")
    return SimpleNamespace(path=path, options=_json(os.path.join(path, "tune.json"))["options"],
                           result=_json(result) if os.path.exists(result) else None,
                           best=open(best).read() if os.path.exists(best) else None,
                           **_tables(path, {"evaluations": "evaluations.csv", "runs": "runs.csv", "pareto": "pareto.csv",
                                            "holdout": "holdout.csv", "holdout_runs": "holdout-runs.csv"}))
