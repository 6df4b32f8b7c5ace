"""Output folders that are complete or absent: every command writes into a
temporary folder beside the target and renames it into place only when all
of it is written.  A failed run leaves the previous folder as it was and no
new (or empty) folder behind."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import ModelDefinitionError

__all__ = ["check_destination", "output_folder"]


def check_destination(out: str | Path, option: str = "--out") -> Path:
    """The folder ``out`` as a Path, or one clear error when it cannot be
    written: it is a file, a parent is a file, or the nearest existing parent
    is not writable.  Cheap: call it before any expensive work."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ModelDefinitionError(f"{option} {out}: is an existing file, expected a folder (new or to replace)")
    anc = out.parent if not out.exists() else out
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise ModelDefinitionError(f"{option} {out}: {anc} is a file, so the folder cannot be made")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise ModelDefinitionError(f"{option} {out}: {anc} is not writable")
    return out


@contextmanager
def output_folder(out: str | Path, option: str = "--out") -> Iterator[Path]:
    """``with output_folder(out) as tmp:`` write everything into ``tmp``; on
    success ``tmp`` replaces ``out``, on an exception it is removed and
    ``out`` (if any) is untouched."""
    out = check_destination(out, option)
    created = []
    p = out.parent
    while not p.exists():
        created.append(p)
        p = p.parent
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        for d in created:  # innermost first: only the folders this call made, and only if empty
            try:
                d.rmdir()
            except OSError:
                break
        raise
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
        old.rmdir()
        out.rename(old)
        tmp.rename(out)
        shutil.rmtree(old, ignore_errors=True)
    else:
        tmp.rename(out)
