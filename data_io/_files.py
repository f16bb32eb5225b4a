"""File helpers shared by the ``data_io`` writers.

The module is private to the package (not for users of ``data_io``); its
names are public so that the writers in ``data_io.instruments`` import them.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Sequence

__all__ = ["atomic_write"]


def atomic_write(path: Path, chunks: Sequence[bytes]) -> None:
    """Write all of ``chunks`` to a temporary file beside ``path``, then rename it over ``path``.

    The temporary file is in the same folder, so ``os.replace`` is a rename on
    one file system: ``path`` holds either its old content or all of the new
    one, never part of it. On any failure the temporary file is removed and
    the error re-raised.
    """
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    handle, temporary = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(handle, "wb") as stream:
            for chunk in chunks:
                stream.write(chunk)
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise
