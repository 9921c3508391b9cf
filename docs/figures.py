"""Make the figures of the docs from an ``ehst compare`` output folder.

    ehst compare scenarios/paper_random.toml --controllers smc,asmc,ismc,aismc --out out/paper
    python docs/figures.py out/paper docs/img/pose_error_z.png

    ehst compare scenarios/elcentro.toml --controllers smc,asmc,ismc,aismc,threestate \
        --jobs 2 --out out/elcentro
    python docs/figures.py --spectra out/elcentro docs/img/elcentro_response_spectrum_z.png
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ehst.cosim.recorder import read_results_csv  # noqa: E402

CONTROLLERS = ("smc", "asmc", "ismc", "aismc")


def pose_error_figure(compare_dir: Path, out: Path, axis: int = 3, t_end: float = 2.0) -> Path:
    """Reference minus synthesised pose on DOF ``axis`` (1-based) for each controller, in um."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5), sharex=True,
                                      gridspec_kw={"height_ratios": [1, 1.4]})
    for name in CONTROLLERS:
        columns, data = read_results_csv(compare_dir / name / "results.csv")
        t = data[:, 0]
        keep = t <= t_end
        ref = data[:, 1 + columns.index(f"reference.pose_ref[{axis}]")]
        pose = data[:, 1 + columns.index(f"mapping.pose[{axis}]")]
        if name == CONTROLLERS[0]:
            top.plot(t[keep], 1e3 * ref[keep], "k", lw=1.0, label="reference")
        bottom.plot(t[keep], 1e6 * (ref - pose)[keep], lw=0.9, label=name.upper())
    top.set_ylabel("Z pose (mm)")
    top.legend(loc="upper right", fontsize=8)
    bottom.set_ylabel("Z pose error (µm)")
    bottom.set_xlabel("time (s)")
    bottom.legend(loc="upper right", ncol=4, fontsize=8)
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    fig.suptitle("Paper scenario: random 0.1-10 Hz, RMS 0.881 mm on X, Y, Z (first 2 s)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    return out


def spectrum_figure(compare_dir: Path, out: Path, axis: str = "Z") -> Path:
    """TRS of every compared controller against the RRS and its band on ``axis``."""
    import json
    import shutil
    import tempfile

    from ehst.analysis.plots import save_spectrum_plots

    comparison = json.loads((compare_dir / "comparison.json").read_text())
    spectra = {name.upper() if name != "threestate" else "ThreeState": m["response_spectrum"]
               for name, m in comparison.items()}
    settings = next(iter(comparison.values()))["settings"]["response_spectrum"]
    with tempfile.TemporaryDirectory() as tmp:
        paths = save_spectrum_plots(Path(tmp), spectra, settings["band_pct"],
                                    settings["damping"])
        shutil.copy(next(p for p in paths if p.stem.endswith(f"_{axis}")), out)
    return out


if __name__ == "__main__":
    if sys.argv[1] == "--spectra":
        print(spectrum_figure(Path(sys.argv[2]), Path(sys.argv[3])))
    else:
        print(pose_error_figure(Path(sys.argv[1]), Path(sys.argv[2])))
