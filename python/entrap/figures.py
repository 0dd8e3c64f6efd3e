"""Figures like the paper's Figs. 4 to 10 and a report, from what runs wrote.

Usage (Debian's python3 with python3-matplotlib):
    /usr/bin/python3 experiments/report.py COMPARE_DIR [RUN_DIR ...] [--out DIR]

COMPARE_DIR is an `entrap compare` folder (runs.csv, aggregate.csv,
tests.csv); each RUN_DIR an `entrap run` folder (run.json, metrics.csv,
trace.csv) of one controller, for the time series (Figs. 4, 5, 8 to 10).
Writes PNG figures and report.md into DIR (default COMPARE_DIR/report).

    /usr/bin/python3 experiments/report.py TUNE_DIR [TUNE_DIR ...] [--out DIR]

For `entrap tune` folders (tune.json, evaluations.csv, result.json): the
convergence of each tuning (best feasible value of the first objective
against evaluations), with two or more objectives the Pareto fronts side by
side, and a report of the best parameters on the tuning and the held-out
seeds (default DIR: the first TUNE_DIR/report).

    /usr/bin/python3 experiments/report.py SWEEP_DIR [--out DIR]

For an `entrap sweep` folder (sweep.json, aggregate.csv): one figure per
indicator against each varied key, the mean with its 95 % interval, one
line per controller (and per value of the other varied keys), and a
report.md listing them (default DIR: SWEEP_DIR/report).
Reads only files; runs no simulation.

From Python, with the package installed: entrap.report(COMPARE_DIR,
RUN_DIR, ..., out=DIR) (and the same for tune and sweep folders) returns
the folder it wrote; it draws with the session's matplotlib backend and
closes every figure it made.
"""
import csv
import json
import math
import os
import sys

import matplotlib.pyplot as plt

COLOURS = {"agent": "tab:blue", "grn": "tab:orange"}


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def column(rows, controller, key):
    return [float(r[key]) for r in rows if r["controller"] == controller and r[key] != ""]


def boxplot(ax, rows, controllers, key, title, unit):
    data = [column(rows, c, key) for c in controllers]
    labels = [f"{c}\n({len(d)} of {sum(1 for r in rows if r['controller'] == c)} runs)" for c, d in zip(controllers, data)]
    shown = [d if d else [math.nan] for d in data]
    parts = ax.boxplot(shown, patch_artist=True)
    ax.set_xticks(range(1, len(labels) + 1), labels)
    for patch, c in zip(parts["boxes"], controllers):
        patch.set_facecolor(COLOURS.get(c, "tab:gray"))
        patch.set_alpha(0.6)
    ax.set_title(title)
    ax.set_ylabel(unit)


class BadInput(Exception):
    """An input folder that cannot be reported: one line, exit 2."""


TRACE_HEADER = "step,kind,id,x,y,vx,vy,target"


def check_trace(path, steps, agents, targets):
    """A trace.csv written whole by `entrap run` for a run of `steps` steps."""
    try:
        with open(path, newline="", encoding="utf-8", errors="replace") as f:
            header = f.readline().rstrip("\r\n")
            if header != TRACE_HEADER:
                raise BadInput(f"{path}:1: not an entrap trace (expected the header {TRACE_HEADER})")
            rows_per_step, last, count, lineno = agents + targets, -1, 0, 1
            for line in f:
                lineno += 1
                if not line.endswith("\n"):
                    raise BadInput(f"{path}:{lineno}: the last line is cut")
                cells = line.rstrip("\r\n").split(",")
                if len(cells) != 8:
                    raise BadInput(f"{path}:{lineno}: expected 8 fields, got {len(cells)}")
                try:
                    step = int(cells[0])
                    float(cells[3]), float(cells[4]), float(cells[5]), float(cells[6])
                except ValueError:
                    raise BadInput(f"{path}:{lineno}: a number is not a number")
                if step != last:
                    if last >= 0 and count != rows_per_step:
                        raise BadInput(f"{path}:{lineno}: step {last} has {count} rows, expected {rows_per_step}")
                    if step != last + 1:
                        raise BadInput(f"{path}:{lineno}: expected step {last + 1}, got {step}")
                    last, count = step, 0
                count += 1
            if last < 0 or count != rows_per_step:
                raise BadInput(f"{path}: the last step is incomplete")
            if last != steps:
                raise BadInput(f"{path}: ends at step {last} but run.json says the run had {steps} (a cut trace?)")
    except OSError as e:
        raise BadInput(f"{path}: cannot read ({e.strerror})")


def load_run(run_dir):
    path = os.path.join(run_dir, "run.json")
    try:
        with open(path) as f:
            meta = json.load(f)
    except OSError as e:
        raise BadInput(f"{path}: cannot read ({e.strerror})")
    except ValueError as e:
        raise BadInput(f"{path}: not valid JSON ({e})")
    try:
        scenario = meta["scenario"]
        controller, seed, steps = scenario["controller"]["name"], meta["seed"], meta["steps"]
        agents = scenario["agents"]["count"] if "positions" not in scenario["agents"] else len(scenario["agents"]["positions"])
        targets = len(scenario["targets"]["priorities"])
    except (KeyError, TypeError) as e:
        raise BadInput(f"{path}: missing key {e} (not a whole entrap run.json)")
    metrics_path = os.path.join(run_dir, "metrics.csv")
    try:
        metrics = read_csv(metrics_path)
    except OSError as e:
        raise BadInput(f"{metrics_path}: cannot read ({e.strerror})")
    if len(metrics) != steps + 1 or any(None in r.values() for r in metrics):
        raise BadInput(f"{metrics_path}: expected {steps + 1} whole rows (steps 0 to {steps}), got {len(metrics)}")
    trace = os.path.join(run_dir, "trace.csv")
    check_trace(trace, steps, agents, targets)
    return {
        "controller": controller,
        "seed": seed,
        "metrics": metrics,
        "trace": trace,
        "targets": len([k for k in metrics[0] if k.startswith("near_") and not k.startswith("near_committed")]),
    }


def velocity_correlation(trace_path):
    """Per agent per step: cos of the angle between v(t) and v(t-1) (1 if both are zero, 0 if one is)."""
    prev, series = {}, {}
    with open(trace_path, newline="") as f:
        for r in csv.DictReader(f):
            if r["kind"] != "agent":
                continue
            i, v = int(r["id"]), (float(r["vx"]), float(r["vy"]))
            if i in prev:
                u = prev[i]
                a, b = math.hypot(*v), math.hypot(*u)
                c = 1.0 if a == 0 and b == 0 else 0.0 if a == 0 or b == 0 else max(-1.0, min(1.0, (v[0] * u[0] + v[1] * u[1]) / (a * b)))
                series.setdefault(i, []).append(c)
            prev[i] = v
    return [series[i] for i in sorted(series)]


def tune_report(dirs, out):
    """Figures and report.md of one or more `entrap tune` folders."""
    out = out or os.path.join(dirs[0], "report")
    os.makedirs(out, exist_ok=True)
    tunes = []
    for d in dirs:
        with open(os.path.join(d, "tune.json")) as f:
            tune = json.load(f)
        with open(os.path.join(d, "result.json")) as f:
            result = json.load(f)
        rows = read_csv(os.path.join(d, "evaluations.csv"))
        o = tune["options"]
        objectives = [(m, False) for m in o["minimize"]] + [(m, True) for m in o["maximize"]]
        label = f"{tune['resolved_defaults']['controller']['name']} ({os.path.basename(os.path.normpath(d))})"
        tunes.append({"dir": d, "tune": tune, "result": result, "rows": rows, "objectives": objectives, "label": label})
    figures = []

    def save(fig, name, caption):
        fig.tight_layout()
        fig.savefig(os.path.join(out, name), dpi=110)
        plt.close(fig)
        figures.append((name, caption))

    # Convergence: every evaluation of the first objective, and the best feasible so far.
    fig, axes = plt.subplots(1, len(tunes), figsize=(6 * len(tunes), 4), squeeze=False)
    for ax, t in zip(axes[0], tunes):
        name, maximize = t["objectives"][0]
        xs = [int(r["evaluation"]) for r in t["rows"]]
        ys = [float(r[name]) for r in t["rows"]]
        ok = [r["feasible"] == "1" for r in t["rows"]]
        ax.scatter([x for x, k in zip(xs, ok) if k], [y for y, k in zip(ys, ok) if k], s=4, c="0.6", label="feasible")
        ax.scatter([x for x, k in zip(xs, ok) if not k], [y for y, k in zip(ys, ok) if not k], s=6, c="tab:red", marker="x",
                   label="constraints not met")
        best, line = None, []
        for y, k in zip(ys, ok):
            if k and (best is None or (y > best if maximize else y < best)):
                best = y
            line.append(best if best is not None else math.nan)
        ax.plot(xs, line, c="tab:blue", label="best feasible so far")
        ax.set_xlabel("evaluation")
        ax.set_ylabel(name)
        ax.set_title(t["label"])
        ax.legend(fontsize=7)
    save(fig, "tune_convergence.png", "Convergence: every evaluation's first objective on the tuning seeds and the best feasible so far.")

    # Fronts: the feasible evaluations and the non-dominated ones, for the first two objectives.
    multi = [t for t in tunes if len(t["objectives"]) > 1 and os.path.exists(os.path.join(t["dir"], "pareto.csv"))]
    if multi:
        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        for k, t in enumerate(multi):
            (a, _), (b, _) = t["objectives"][0], t["objectives"][1]
            colour = f"C{k}"
            feas = [r for r in t["rows"] if r["feasible"] == "1"]
            ax.scatter([float(r[a]) for r in feas], [float(r[b]) for r in feas], s=3, c=colour, alpha=0.15)
            front = sorted(read_csv(os.path.join(t["dir"], "pareto.csv")), key=lambda r: float(r[a]))
            ax.plot([float(r[a]) for r in front], [float(r[b]) for r in front], "o-", c=colour, ms=4, label=t["label"] + " front")
            ax.set_xlabel(a)
            ax.set_ylabel(b)
        ax.legend(fontsize=8)
        ax.set_title("Pareto fronts on the tuning seeds")
        save(fig, "tune_front.png", "Pareto fronts (feasible evaluations faint, the non-dominated ones joined), on the tuning seeds.")

    with open(os.path.join(out, "report.md"), "w") as f:
        f.write("# Tuning report\n\n")
        for t in tunes:
            o, r = t["tune"]["options"], t["result"]
            f.write(f"## {t['label']}\n\n{r['algorithm']}, population {r['population']}, {r['evaluations']} evaluations of "
                    f"{o['seeds']} seeds ({r['tuning_seeds'][0]} to {r['tuning_seeds'][1]}).\n\n")
            if r.get("best") is None:
                f.write("No evaluation met the constraints.\n\n")
                continue
            f.write("| parameter | best |\n|---|---|\n")
            for k, v in r["best"]["parameters"].items():
                f.write(f"| {k} | {v:.6g} |\n")
            f.write("\n| | " + " | ".join(list(r["best"]["objectives"]) + list(r["best"].get("constraints", {}))) + " |\n")
            f.write("|---|" + "---|" * (len(r["best"]["objectives"]) + len(r["best"].get("constraints", {}))) + "\n")
            rows = [("best, tuning seeds", r["best"])]
            if "holdout" in r:
                h = r["holdout_seeds"]
                rows += [(f"best, held-out seeds {h[0]} to {h[1]}", r["holdout"]["best"]),
                         (f"scenario's own values, held-out seeds", r["holdout"]["defaults"])]
            for name, vals in rows:
                cells = [f"{v:.4g}" for v in vals["objectives"].values()] + [f"{v:.4g}" for v in vals.get("constraints", {}).values()]
                f.write(f"| {name} | " + " | ".join(cells) + " |\n")
            f.write("\n")
        for name, caption in figures:
            f.write(f"![{caption}]({name})\n\n{caption}\n\n")
    print(f"wrote {out}/ (report.md and {len(figures)} figures)")
    return 0


def sweep_report(sweep_dir, out):
    """Figures of each indicator against each varied key, from aggregate.csv."""
    out = out or os.path.join(sweep_dir, "report")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(sweep_dir, "sweep.json")) as f:
        options = json.load(f)["options"]
    keys = [v.split("=", 1)[0] for v in options["vary"]]
    rows = read_csv(os.path.join(sweep_dir, "aggregate.csv"))
    # The entrapment rate: the share of runs where all targets were entrapped at once.
    for r in [r for r in rows if r["indicator"] == "first_step_all_targets_entrapped_at_once"]:
        rate = int(r["runs_with_value"]) / int(r["runs"])
        rows.append(dict(r, indicator="rate_all_targets_entrapped_at_once", mean=str(rate), ci95_lo=str(rate), ci95_hi=str(rate)))
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    indicators = list(dict.fromkeys(r["indicator"] for r in rows))
    indicators = indicators[-1:] + indicators[:-1]

    def as_number(v):
        try:
            return float(v)
        except ValueError:
            return None

    figures = []
    for key in keys:
        others = [k for k in keys if k != key]
        values = list(dict.fromkeys(r[key] for r in rows))
        numeric = all(as_number(v) is not None for v in values)
        xs = {v: (as_number(v) if numeric else i) for i, v in enumerate(values)}
        groups = list(dict.fromkeys(tuple(r[k] for k in others) for r in rows))
        n = len(indicators)
        cols = 3
        fig, axes = plt.subplots((n + cols - 1) // cols, cols, figsize=(5 * cols, 3.4 * ((n + cols - 1) // cols)), squeeze=False)
        for ax, ind in zip(axes.flat, indicators):
            for ci, c in enumerate(controllers):
                for gi, g in enumerate(groups):
                    pts = [r for r in rows if r["indicator"] == ind and r["controller"] == c and tuple(r[k] for k in others) == g]
                    pts = [r for r in pts if r["mean"] != ""]
                    pts.sort(key=lambda r: xs[r[key]])
                    if not pts:
                        continue
                    x = [xs[r[key]] for r in pts]
                    m = [float(r["mean"]) for r in pts]
                    lo = [float(r["ci95_lo"]) for r in pts]
                    hi = [float(r["ci95_hi"]) for r in pts]
                    label = c + "".join(f", {k}={v}" for k, v in zip(others, g))
                    style = ["-", "--", ":", "-."][gi % 4]
                    colour = COLOURS.get(c, f"C{ci}")
                    ax.plot(x, m, style, marker="o", ms=3, c=colour, label=label, alpha=1.0 if len(groups) == 1 else 0.35 + 0.65 * (gi + 1) / len(groups))
                    ax.fill_between(x, lo, hi, color=colour, alpha=0.12)
            ax.set_title(ind, fontsize=9)
            ax.set_xlabel(key)
            if numeric and all(xs[v] > 0 for v in values) and max(xs.values()) / min(xs.values()) >= 8:
                ax.set_xscale("log")
            if not numeric:
                ax.set_xticks(list(xs.values()), values)
        for ax in list(axes.flat)[n:]:
            ax.axis("off")
        handles, labels = axes.flat[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower right", fontsize=7, ncol=max(1, len(controllers)))
        name = f"sweep_{key.replace('.', '_')}.png"
        fig.tight_layout()
        fig.savefig(os.path.join(out, name), dpi=100)
        plt.close(fig)
        figures.append((name, f"Every indicator against {key}: mean and 95 % bootstrap interval over the seeds, per controller"
                              + (f" and value of {', '.join(others)}" if others else "") + "."))
    with open(os.path.join(out, "report.md"), "w") as f:
        f.write(f"# Sweep: {os.path.basename(os.path.normpath(sweep_dir))}\n\n")
        f.write(f"{options['scenario']}, varied: {', '.join(options['vary'])}{' (zipped)' if options['zip'] else ''}; "
                f"controllers {options['controllers']}; {options['seeds']} seeds per point from seed {options['first_seed']}.\n\n")
        for name, caption in figures:
            f.write(f"![{caption}]({name})\n\n{caption}\n\n")
    print(f"wrote {out}/ (report.md and {len(figures)} figures)")
    return 0


def main(argv):
    args = [a for a in argv[1:]]
    out = None
    if "--out" in args:
        k = args.index("--out")
        out = args[k + 1]
        del args[k : k + 2]
    if not args:
        print(__doc__, file=sys.stderr)
        return 2
    if os.path.exists(os.path.join(args[0], "tune.json")):
        return tune_report(args, out)
    if os.path.exists(os.path.join(args[0], "sweep.json")):
        return sweep_report(args[0], out)
    compare_dir, run_dirs = args[0], args[1:]
    out = out or os.path.join(compare_dir, "report")
    os.makedirs(out, exist_ok=True)
    rows = read_csv(os.path.join(compare_dir, "runs.csv"))
    aggregate = read_csv(os.path.join(compare_dir, "aggregate.csv"))
    tests = read_csv(os.path.join(compare_dir, "tests.csv"))
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    runs = [load_run(d) for d in run_dirs]
    figures = []

    def save(fig, name, caption):
        fig.tight_layout()
        path = os.path.join(out, name)
        fig.savefig(path, dpi=110)
        plt.close(fig)
        figures.append((name, caption))

    # Figs. 4 and 5: a per-run summary, then each single run's per-target series.
    def summary_and_series(key, title, unit, column_fmt, series_title, name, caption, width=1.5):
        fig, axes = plt.subplots(1, 1 + len(runs), figsize=(5 + 5 * len(runs), 4))
        axes = axes if len(runs) else [axes]
        boxplot(axes[0], rows, controllers, key, title, unit)
        for ax, run in zip(axes[1:], runs):
            steps = [int(m["step"]) for m in run["metrics"]]
            for k in range(run["targets"]):
                ax.plot(steps, [int(m[column_fmt.format(k)]) for m in run["metrics"]], label=f"target {k}", lw=width)
            ax.set_title(f"{series_title}, {run['controller']} (seed {run['seed']})")
            ax.set_xlabel("step")
            ax.legend()
        save(fig, name, caption)

    summary_and_series("mean_grouping_imbalance", "Grouping imbalance per run", "agents (0: even split)", "near_{}",
                       "Agents within 32 m", "fig4_agents_per_target.png", "Agents near each target (the paper's Fig. 4).")
    summary_and_series("mean_sector_occupancy", "Mean sector occupancy per run", "fraction of sectors", "occupied_{}",
                       "Occupied sectors", "fig5_sector_occupancy.png", "Sector occupancy around the targets (the paper's Fig. 5).", 0.8)

    # Figs. 6 and 7: time and distance to entrap.
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    boxplot(axes[0], rows, controllers, "first_step_one_target_entrapped", "First step one target entrapped", "step")
    boxplot(axes[1], rows, controllers, "first_step_all_targets_entrapped_at_once", "First step all targets at once", "step")
    boxplot(axes[2], rows, controllers, "mean_distance_to_entrap_all_m", "Mean distance to entrap all", "m")
    save(fig, "fig6_7_time_distance.png", "Time to entrap one and all targets, and distance travelled until then (the paper's Figs. 6, 7). Runs that never entrap are counted under each box.")

    # Fig. 8: minimum inter-agent distance.
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    boxplot(axes[0], rows, controllers, "min_inter_agent_distance_m", "Smallest inter-agent distance per run", "m")
    for run in runs:
        steps = [int(m["step"]) for m in run["metrics"]]
        axes[1].plot(steps, [float(m["min_distance"]) for m in run["metrics"]], label=f"{run['controller']} (seed {run['seed']})",
                     color=COLOURS.get(run["controller"]), lw=0.8)
    axes[1].set_title("Smallest inter-agent distance per step")
    axes[1].set_xlabel("step")
    axes[1].set_ylabel("m")
    if runs:
        axes[1].legend()
    save(fig, "fig8_min_distance.png", "Minimum inter-agent distance (the paper's Fig. 8).")

    # Figs. 9 and 10: velocity correlation per agent per step.
    if runs:
        fig, axes = plt.subplots(len(runs), 1, figsize=(12, 2.6 * len(runs)), squeeze=False)
        for ax, run in zip(axes[:, 0], runs):
            corr = velocity_correlation(run["trace"])
            im = ax.imshow(corr, aspect="auto", cmap="RdBu", vmin=-1, vmax=1, interpolation="nearest")
            ax.set_title(f"Velocity correlation per agent, {run['controller']} (seed {run['seed']})")
            ax.set_ylabel("agent")
            ax.set_xlabel("step")
            fig.colorbar(im, ax=ax)
        save(fig, "fig9_10_velocity_correlation.png", "Velocity correlation of each agent at each step (the paper's Figs. 9, 10).")

    # The report.
    with open(os.path.join(out, "report.md"), "w") as f:
        f.write(f"# AGENT against GRN: {os.path.basename(os.path.normpath(compare_dir))}\n\n")
        f.write(f"From `{compare_dir}` ({len(rows)} runs) and {len(runs)} single runs. Mean [95 % bootstrap interval] "
                "over the runs with a value; p: two-sided Mann-Whitney.\n\n")
        f.write("| indicator | " + " | ".join(controllers) + " | p |\n|---|" + "---|" * (len(controllers) + 1) + "\n")
        by = {(a["indicator"], a["controller"]): a for a in aggregate}
        pvals = {t["indicator"]: t["p_two_sided"] for t in tests}
        for ind in dict.fromkeys(a["indicator"] for a in aggregate):
            cells = []
            for c in controllers:
                a = by.get((ind, c))
                if not a or a["mean"] == "":
                    cells.append(f"never (0 of {a['runs'] if a else '?'})")
                else:
                    cells.append(f"{float(a['mean']):.4g} [{float(a['ci95_lo']):.4g}, {float(a['ci95_hi']):.4g}] ({a['runs_with_value']} of {a['runs']})")
            p = pvals.get(ind, "")
            f.write(f"| {ind} | " + " | ".join(cells) + f" | {float(p):.2g} |\n" if p != "" else f"| {ind} | " + " | ".join(cells) + " | |\n")
        f.write("\n")
        for name, caption in figures:
            f.write(f"![{caption}]({name})\n\n{caption}\n\n")
    print(f"wrote {out}/ (report.md and {len(figures)} figures)")
    return 0


def report(*folders, out=None):
    """Writes the figures and report.md for `folders` (a compare folder and
    run folders, tune folders, or a sweep folder) into `out` (default: a
    report/ folder inside the first); returns the folder written. A folder
    that cannot be reported raises ValueError with one line."""
    args = [os.fspath(f) for f in folders]
    if not args:
        raise ValueError("report: give a compare, tune or sweep folder")
    if out is not None:
        args += ["--out", os.fspath(out)]
    try:
        status = main(["report"] + args)
    except BadInput as e:
        raise ValueError("report: %s" % e) from None
    except (OSError, KeyError, IndexError) as e:
        raise ValueError("report: cannot read the inputs (%s: %s); give folders written whole by entrap" % (type(e).__name__, e)) from None
    if status != 0:
        raise ValueError("report: nothing written (status %d)" % status)
    return os.fspath(out) if out is not None else os.path.join(args[0], "report")


def cli(argv):
    """The command line (experiments/report.py): the exit status."""
    try:
        return main(argv)
    except BadInput as e:
        print(f"report: {e}", file=sys.stderr)
        return 2
    except (OSError, KeyError, ValueError, IndexError) as e:
        # A folder of the wrong kind or cut short: one line, not a traceback.
        print(f"report: cannot read the inputs ({type(e).__name__}: {e}); give folders written whole by entrap", file=sys.stderr)
        return 2
