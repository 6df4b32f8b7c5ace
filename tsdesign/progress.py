"""Progress bars for long work: shown on a terminal, silent otherwise."""

from __future__ import annotations

import sys

__all__ = ["progress_bar"]


def progress_bar(total: int, enabled: bool | None = None, *, unit: str = "it", desc: str | None = None):
    """A ``tqdm`` bar when ``enabled`` (default: stderr is a terminal), else None."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit=unit, desc=desc, leave=False)
