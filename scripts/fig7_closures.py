#!/usr/bin/env python
"""Paper Fig. 7 for two (or more) closures side by side: the threshold
curves of several sweep files overlaid in the four panels, and a markdown
table per panel: the threshold at the baseline value of the swept
parameter, its min and max over the sweep for each file, the relative
spread (max - min)/(threshold at the baseline), and the largest relative
difference of each file from the first, max |u_B - u_A|/u_A, over the
points both hold.

    meso-ddt sweep runs/fig7.toml -o fig7_A.nc
    meso-ddt sweep runs/fig7_closure_b.toml -o fig7_B.nc
    python scripts/fig7_closures.py fig7_A.nc fig7_B.nc -o fig7_closures.png

Curves are labelled by each file's closure (its sweeps' ``baseline``
attribute; closure A when unset) unless ``--labels`` is given.
"""
import argparse
import os
import sys

import numpy as np

import _figcommon  # noqa: F401  (puts the repository on sys.path)

from meso_ddt.params import DEFAULT
from meso_ddt.figures import PARAM_LABELS, fig7_closures, save
from meso_ddt.studies import open_sweeps
from meso_ddt.tomlio import embedded


def baseline_changes(ds) -> dict:
    """The Params changes of a sweep's baseline (its ``baseline`` attribute)."""
    return embedded(ds.attrs.get("baseline", ""))


def file_label(sweeps) -> str:
    for name, ds in sweeps.items():
        if name != "/":
            return f"closure {baseline_changes(ds).get('closure', DEFAULT.closure)}"
    return "?"


def baseline_threshold(ds):
    """(baseline value of the swept parameter, threshold there (m/s)):
    the sweep's point at the baseline, else linear interpolation."""
    dim = ds["u_p_threshold"].dims[0]
    x0 = getattr(DEFAULT.replace(**baseline_changes(ds)), dim)
    x, u = ds[dim].values, ds["u_p_threshold"].values
    hit = np.isclose(x, x0, rtol=1e-9, atol=0.0)
    return x0, float(u[hit][0]) if hit.any() else float(np.interp(x0, x, u))


def fmt_x(dim, v):
    scale = PARAM_LABELS.get(dim, (dim, 1.0))[1]
    return f"{v * scale:g}" + (" um" if dim == "R" else "")


def table(sweeps_by_label: dict) -> str:
    labels = list(sweeps_by_label)
    first = sweeps_by_label[labels[0]]
    names = [k for k in first if k != "/"]
    head = ["panel", "parameter", "baseline"]
    for lab in labels:
        head += [f"{lab}: at baseline (m/s)", f"{lab}: min-max (m/s)", f"{lab}: spread"]
    head += [f"max rel. diff. {lab} vs {labels[0]}" for lab in labels[1:]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name in names:
        ref = first[name]
        dim = ref["u_p_threshold"].dims[0]
        if ref["u_p_threshold"].ndim != 1:
            lines.append(f"| {name} | {dim} (grid) | " + " | ".join("-" * (len(head) - 2)) + " |")
            continue
        x0, _ = baseline_threshold(ref)
        row = [ref.attrs.get("label", name), dim, fmt_x(dim, x0)]
        for lab in labels:
            ds = sweeps_by_label[lab].get(name)
            if ds is None:
                row += ["-", "-", "-"]
                continue
            _, u0 = baseline_threshold(ds)
            u = ds["u_p_threshold"].values
            row += [f"{u0:.2f}", f"{np.nanmin(u):.2f}-{np.nanmax(u):.2f}",
                    f"{(np.nanmax(u) - np.nanmin(u)) / u0 * 100:.1f} %"]
        for lab in labels[1:]:
            ds = sweeps_by_label[lab].get(name)
            if ds is None:
                row.append("-")
                continue
            a = ref["u_p_threshold"].to_series()
            b = ds["u_p_threshold"].to_series()
            common = a.index.intersection(b.index)
            d = np.abs(b[common].values / a[common].values - 1.0)
            i = int(np.nanargmax(d))
            row.append(f"{d[i] * 100:.2f} % (at {fmt_x(dim, common[i])})")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+", help="sweep files (meso-ddt sweep ... -o FILE.nc)")
    ap.add_argument("-o", "--output", default="fig7_closures.png")
    ap.add_argument("--labels", nargs="+", default=None, help="one curve label per file")
    a = ap.parse_args()
    for f in a.files:
        if not os.path.exists(f):
            sys.exit(f"{f}: no such file")
    if a.labels is not None and len(a.labels) != len(a.files):
        sys.exit(f"--labels: give one label per file ({len(a.files)})")
    sweeps = [open_sweeps(f) for f in a.files]
    labels = a.labels or [file_label(s) for s in sweeps]
    if len(set(labels)) != len(labels):
        labels = [f"{lab} ({os.path.basename(f)})" for lab, f in zip(labels, a.files)]
    by_label = dict(zip(labels, sweeps))
    print(table(by_label))
    print(f"\nwritten {save(fig7_closures(by_label), a.output)}")


if __name__ == "__main__":
    main()
