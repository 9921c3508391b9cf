"""The robustness study's figure and table from its sweeps (one folder per plant parameter).

    python -m ehst.sweep.robustness out/robustness --png docs/robustness_pose_error.png

Every sub-folder of the study folder holding a ``sweep.csv`` is one parameter (its only
``plant.*`` column); rows are grouped by ``controller.fmu``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from .table import SweepTable, read_csv

AXES = ("X", "Y", "Z")


def study_tables(folder) -> dict[str, SweepTable]:
    """``plant parameter column -> SweepTable`` of every sweep in ``folder``'s sub-folders."""
    tables = {}
    for path in sorted(Path(folder).glob("*/sweep.csv")):
        table = read_csv(path)
        names = [c for c in table.columns if c.startswith("plant.")]
        if len(names) == 1:
            tables[names[0]] = table
    return tables


def pose_error_series(table: SweepTable, parameter: str) -> dict[str, tuple]:
    """``controller -> (parameter values, {axis: pose-error RMS (m)})``, values ascending;
    failed runs give NaN."""
    series = {}
    controllers = table.column("controller.fmu")
    values = table.column(parameter)
    for controller in dict.fromkeys(controllers):
        keep = controllers == controller
        order = np.argsort(values[keep])
        series[str(controller)] = (values[keep][order], {
            axis: table.column(f"pose_error.{axis}.rms")[keep][order]
            if f"pose_error.{axis}.rms" in table.columns else np.full(order.size, np.nan)
            for axis in AXES})
    return series


def markdown_table(tables: dict[str, SweepTable]) -> str:
    """One Markdown table per parameter: rows = values, columns = controllers, cells =
    pose-error RMS X / Y / Z in um."""
    blocks = []
    for parameter, table in tables.items():
        series = pose_error_series(table, parameter)
        controllers = list(series)
        values = next(iter(series.values()))[0]
        lines = [f"Pose-error RMS X / Y / Z (um) against `{parameter}`", "",
                 f"| {parameter} | " + " | ".join(controllers) + " |",
                 "|---:|" + "---:|" * len(controllers)]
        for i, value in enumerate(values):
            cells = []
            for name in controllers:
                rms = series[name][1]
                cells.append(" / ".join("failed" if np.isnan(rms[a][i]) else
                                        f"{1e6 * rms[a][i]:.2f}" for a in AXES))
            lines.append(f"| {value:.4g} | " + " | ".join(cells) + " |")
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks) + "\n"


def save_plot(tables: dict[str, SweepTable], png) -> Path:
    """One panel per parameter: pose-error RMS (X, Y, Z combined as the root of the mean of
    the squares, um) against the parameter value, one line per controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(tables), figsize=(4.2 * len(tables), 3.6), squeeze=False)
    for ax, (parameter, table) in zip(axes[0], tables.items(), strict=True):
        for name, (values, rms) in pose_error_series(table, parameter).items():
            combined = np.sqrt(np.mean([rms[a] ** 2 for a in AXES], axis=0))
            ax.plot(values, 1e6 * combined, "o-", label=name)
        ax.set_xlabel(parameter)
        ax.set_ylabel("pose-error RMS, X Y Z (um)")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend()
    fig.tight_layout()
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ehst.sweep.robustness",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="the study folder (one sweep per sub-folder)")
    parser.add_argument("--png", type=Path, default=None, help="write the figure here")
    args = parser.parse_args(argv)
    tables = study_tables(args.folder)
    if not tables:
        print(f"ehst: error: {args.folder}: no sub-folder with a sweep.csv of one plant.* "
              "parameter", file=sys.stderr)
        return 2
    print(markdown_table(tables))
    if args.png is not None:
        print(save_plot(tables, args.png), file=sys.stderr)
    return 0


if __name__ == "__main__":  # pragma: no cover
    from ..process import exit_without_teardown

    exit_without_teardown(main())
