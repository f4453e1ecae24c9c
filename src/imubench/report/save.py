"""Every figure of a report as PNG and PDF, each written whole (:func:`imubench.io.results.new_file`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def save_figure(fig: Any, out: Path, stem: str, *, overwrite: bool, tight: bool = True) -> list[Path]:
    """``fig`` as ``out/STEM.png`` and ``out/STEM.pdf`` (130 dpi; ``tight``: cropped to what is drawn, for figures
    not laid out by matplotlib's constrained layout); returns the two paths."""
    from imubench.io.results import new_file

    written = []
    if fig.get_layout_engine() is not None:  # lay the figure out once, not again for each format: the layout is most of a save
        fig.draw_without_rendering()
        fig.set_layout_engine("none")
    for suffix in (".png", ".pdf"):
        target = Path(out) / f"{stem}{suffix}"
        with new_file(target, overwrite=overwrite) as tmp:
            fig.savefig(tmp, dpi=130, format=suffix[1:], **({"bbox_inches": "tight"} if tight else {}))
        written.append(target)
    return written
