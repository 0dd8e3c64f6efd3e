#!/usr/bin/python3
"""Figures like the paper's Figs. 4 to 10 and a report, from what runs wrote.

Usage (Debian's python3 with python3-matplotlib):
    /usr/bin/python3 experiments/report.py COMPARE_DIR [RUN_DIR ...] [--out DIR]
    /usr/bin/python3 experiments/report.py TUNE_DIR [TUNE_DIR ...] [--out DIR]
    /usr/bin/python3 experiments/report.py SWEEP_DIR [--out DIR]

The report itself is python/entrap/figures.py, installed with the Python
package (entrap.report(...) from Python); this script runs it from the
source tree without the package's C++ module.
"""
import importlib.util
import os
import sys

import matplotlib

matplotlib.use("Agg")

here = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("entrap_report", os.path.join(here, "..", "python", "entrap", "figures.py"))
report = importlib.util.module_from_spec(spec)
spec.loader.exec_module(report)

if __name__ == "__main__":
    sys.exit(report.cli(sys.argv))
