"""The report's figures as ``data:`` URIs: the PNGs ``ehst run --plot`` and ``ehst compare``
wrote (the same matplotlib code, embedded byte for byte), and the response spectra drawn
again as SVG from the metrics (a few hundred points: smaller than their PNG)."""

from __future__ import annotations

import base64
import io
from pathlib import Path

import matplotlib

from .analysis import spectrum_figures
from .model import EmbeddedFigure

#: the figures of plots.save_run_plots per axis, in the page's order, with their captions
RUN_FIGURES = (("pose", "Pose tracking"), ("pose_error", "Pose error"),
               ("acc", "Acceleration tracking"), ("acc_error", "Acceleration error"),
               ("acc_psd", "Acceleration PSD"))
AXES = ("X", "Y", "Z", "Rx", "Ry", "Rz")


def folder_figures(folder: Path, skip_spectra: bool) -> list[EmbeddedFigure]:
    """The PNG figures in ``folder``: those of ``save_run_plots`` first (axis by axis), then
    any other ``*.png`` by name; ``response_spectrum_*.png`` left out if ``skip_spectra``."""
    known = [(folder / f"{stem}_{axis}.png", f"{caption}, {axis}")
             for axis in AXES for stem, caption in RUN_FIGURES]
    known_paths = {path for path, _ in known}
    others = [(path, path.stem.replace("_", " ")) for path in sorted(folder.glob("*.png"))
              if path not in known_paths
              and not (skip_spectra and path.name.startswith("response_spectrum_"))]
    return [EmbeddedFigure(caption, png_data_uri(path.read_bytes()))
            for path, caption in known + others if path.is_file()]


def png_data_uri(data: bytes) -> str:
    """``data:image/png;base64,...`` of PNG bytes."""
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def spectrum_svgs(spectra: dict, band_pct, damping: float) -> list[EmbeddedFigure]:
    """The response spectra (run label -> the ``response_spectrum`` of its metrics), one SVG
    figure per axis with the band, as ``plots.save_spectrum_plots`` draws them."""
    figures = []
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "ehst"}):
        for axis, figure in spectrum_figures(spectra, band_pct, damping).items():
            buffer = io.BytesIO()
            figure.savefig(buffer, format="svg", metadata={"Date": None})
            figures.append(EmbeddedFigure(
                f"Response spectrum, {axis}: TRS against the RRS and its band",
                "data:image/svg+xml;base64," + base64.b64encode(buffer.getvalue()).decode()))
    return figures
