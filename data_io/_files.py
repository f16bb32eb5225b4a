"""File helpers shared by the ``data_io`` readers and writers.

The module is private to the package (not for users of ``data_io``); its
names are public so that the readers and writers in ``data_io`` and
``data_io.instruments`` import them. Every writer of the package goes through
:func:`atomic_write`; every instrument reader takes its file's bytes from
:func:`read_file_bytes`, so a recording stored compressed (``ahrs.csv.xz``,
``NAV_...txt.gz``, as :func:`data_io.synthetic.study.compress_file` writes
them) reads as the plain file would.
"""

from __future__ import annotations

import csv
import gzip
import io
import json
import lzma
import os
import secrets
import stat
import zlib
from pathlib import Path
from typing import Callable, Mapping, Sequence

from data_io.errors import DataFormatError, ParameterError

__all__ = ["COMPRESSION_MAGIC", "FILE_SIZE_LIMIT", "atomic_write", "check_destination", "check_output_folder",
           "read_file_bytes", "read_json_object", "read_text", "write_table"]

COMPRESSION_MAGIC = {"xz": b"\xfd7zXZ\x00", "gzip": b"\x1f\x8b"}
"""The first bytes of an xz (``.xz``) and a gzip (``.gz``) file, by which :func:`read_file_bytes`
knows them whatever their names; no text file starts with either."""

FILE_SIZE_LIMIT = 2**31
"""bytes (2 GiB), the largest recording :func:`read_file_bytes` reads, plain or decompressed: ten times
the largest real one (a 6-minute Tekscan export of two 60 x 21 insoles at 100 Hz is about 200 MB);
an xz file of 1 MB can expand to 8 GB, and this stops it before it exhausts the memory."""

_CHUNK = 2**20
"""bytes decompressed at a time by :func:`read_file_bytes`."""


def read_file_bytes(path: str | os.PathLike, *, limit: int | None = None) -> bytes:
    """The bytes of the file at ``path``, decompressed when it is xz- or gzip-compressed.

    The format is told by the file's first bytes (:data:`COMPRESSION_MAGIC`), not its name, so a plain
    file reads as it is and a compressed one as the plain file it holds. Neither may exceed ``limit``
    bytes (default :data:`FILE_SIZE_LIMIT`): a plain file is measured before it is read, a compressed
    one is decompressed in pieces of :data:`_CHUNK` bytes and refused as soon as its content passes the
    limit, so a small file that expands to gigabytes (a decompression bomb) never allocates more than
    the limit.

    Raises:
        DataFormatError: a compressed file that does not decompress (cut short or corrupt), or a file
            (or its decompressed content) larger than the limit, naming it and the limit.
        OSError: the file system's own failures (no such file).
    """
    limit = FILE_SIZE_LIMIT if limit is None else limit
    path = Path(path)
    size = path.stat().st_size
    if size > limit:
        raise DataFormatError(f"{size} bytes, larger than any recording", file=path,
                              expected=f"at most {limit} bytes (data_io._files.FILE_SIZE_LIMIT)")
    with open(path, "rb") as stream:
        data = stream.read(limit + 1)
    if len(data) > limit:  # grew since it was measured
        raise DataFormatError(f"more than {limit} bytes, larger than any recording", file=path,
                              expected=f"at most {limit} bytes (data_io._files.FILE_SIZE_LIMIT)")
    for kind, magic in COMPRESSION_MAGIC.items():
        if not data.startswith(magic):
            continue
        packed = io.BytesIO(data)
        pieces, total = [], 0
        try:
            with (lzma.LZMAFile(packed, mode="rb", format=lzma.FORMAT_XZ) if kind == "xz"
                  else gzip.GzipFile(fileobj=packed, mode="rb")) as unpacked:
                while piece := unpacked.read(_CHUNK):
                    total += len(piece)
                    if total > limit:
                        raise DataFormatError(
                            f"{kind}-compressed, {len(data)} bytes that expand to more than {limit} bytes",
                            file=path, expected=f"a recording of at most {limit} bytes when decompressed "
                                                f"(data_io._files.FILE_SIZE_LIMIT)")  # fmt: skip
                    pieces.append(piece)
        except (lzma.LZMAError, EOFError, OSError, zlib.error) as error:
            raise DataFormatError(f"{kind}-compressed but does not decompress ({error})", file=path,
                                  expected=f"a complete {kind} file, or the plain file") from None
        return b"".join(pieces)
    return data


def read_text(path: str | os.PathLike, expected: str) -> str:
    """The UTF-8 text of the file at ``path`` (:func:`read_file_bytes`: plain or compressed).

    Raises:
        DataFormatError: not UTF-8, naming the file, the line of the first bad byte and ``expected``.
    """
    data = read_file_bytes(path)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise DataFormatError(f"not UTF-8 text ({error.reason} at byte {error.start})", file=path,
                              line=data[:error.start].count(b"\n") + 1, expected=expected) from None


def read_json_object(path: str | os.PathLike, expected: str) -> dict:
    """The JSON object in the file at ``path`` (UTF-8, plain or compressed); its fields are the caller's to check.

    Raises:
        DataFormatError: not UTF-8 or not JSON (the line named), nested too deeply, or JSON that is not an
            object, naming the file and ``expected``.
    """
    try:
        value = json.loads(read_text(path, expected))
    except json.JSONDecodeError as error:
        raise DataFormatError(f"not JSON ({error.msg})", file=path, line=error.lineno, expected=expected) from None
    except RecursionError:
        raise DataFormatError("nested too deeply", file=path, expected=expected) from None
    if not isinstance(value, dict):
        raise DataFormatError(f"a JSON {type(value).__name__}, not an object", file=path, expected=expected)
    return value


def check_destination(path: str | os.PathLike) -> Path:
    """``path`` as a Path, refused when it is a symbolic link or a folder.

    A writer never writes through a link (it would change a file elsewhere
    than the one named) and never replaces a folder.

    Raises:
        ParameterError: naming the path and what it is.
    """
    path = Path(path)
    if path.is_symlink():
        raise ParameterError(f"{str(path)!r} is a symbolic link; the writers do not follow links",
                             name="path", expected="a regular file or a new name")
    if path.is_dir():
        raise ParameterError(f"{str(path)!r} is a folder", name="path", expected="a file name")
    return path


def check_output_folder(folder: str | os.PathLike, *, files: Sequence[str] = (), name: str = "OUTPUT_DIR") -> Path:
    """``folder`` as a Path, refused before any work when a job could not write its outputs there.

    The folder, or its nearest existing parent, must be a writable folder (not a file, not reached
    through a broken link), and none of ``files`` (the names the job writes in it) may be a folder
    there. The one check of every command's output folder: the demo, the study pipeline, the
    synthetic study.

    Raises:
        ParameterError: naming ``name`` (the option that gave the folder) and what is wrong.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ParameterError(f"{str(folder)!r} exists and is not a folder", name=name,
                             expected="a folder, or a name for a new one")
    existing = folder
    while not existing.exists():
        if existing.is_symlink():
            raise ParameterError(f"{str(existing)!r} is a broken symbolic link", name=name,
                                 expected="a folder, or a name for a new one")
        existing = existing.parent
    if not existing.is_dir():
        raise ParameterError(f"{str(existing)!r} is not a folder, so {str(folder)!r} cannot be made",
                             name=name, expected="a path through folders")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ParameterError(f"{str(existing)!r} is not writable", name=name,
                             expected="a folder this user may write in")
    if existing == folder:
        for file in files:
            if (folder / file).is_dir():
                raise ParameterError(f"{str(folder / file)!r} is a folder, where the job writes a file",
                                     name=name, expected="a folder without folders of these names")
    return folder


def atomic_write(
    path: str | os.PathLike,
    chunks: Sequence[bytes],
    *,
    verify: Callable[[Path], object] | None = None,
) -> None:
    """Write all of ``chunks`` to a temporary file beside ``path``, then rename it over ``path``.

    The temporary file is in the same folder (created exclusively, so nothing
    that exists there, a link included, is opened), flushed to disk
    (``fsync``), then renamed with ``os.replace``, a rename on one file
    system, and the folder is synced: ``path`` holds either its old content
    or all of the new one, never part of it. A file replaced keeps its
    permission bits; a new one gets the process's default (umask).

    Args:
        path: Destination; refused when it is a symbolic link or a folder
            (:func:`check_destination`).
        chunks: The bytes, in order.
        verify: Called with the temporary file's path before the rename
            (e.g. the format's reader): a :class:`DataFormatError` it raises
            means the file would not read back, and the destination is left
            as it was.

    Raises:
        ParameterError: the destination is a symbolic link or a folder.
        DataFormatError: ``verify`` refused the written file (the message
            names the destination, not the temporary file).
        OSError: the file system's own failures (no such folder, no space).
        On any failure the temporary file is removed and ``path`` is untouched.
    """
    path = check_destination(path)
    directory = path.parent if str(path.parent) else Path(".")
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    while True:
        temporary = directory / f"{path.name}.{secrets.token_hex(6)}.tmp"
        try:
            handle = os.open(temporary, flags, 0o666)
            break
        except FileExistsError:
            continue
    try:
        with os.fdopen(handle, "wb") as stream:
            for chunk in chunks:
                stream.write(chunk)
            stream.flush()
            os.fsync(stream.fileno())
        if path.exists():
            os.chmod(temporary, stat.S_IMODE(path.stat().st_mode))
        if verify is not None:
            try:
                verify(temporary)
            except DataFormatError as error:
                raise DataFormatError(
                    f"refused to write a file its reader would refuse: {error.message}",
                    file=path, line=error.line, frame=error.frame, field=error.field,
                    expected=error.expected,
                ) from None  # fmt: skip
        check_destination(path)  # not turned into a link or a folder meanwhile
        os.replace(temporary, path)
    except BaseException:
        if os.path.lexists(temporary):
            os.unlink(temporary)
        raise
    _sync_folder(directory)


def write_table(path: str | os.PathLike, rows: Sequence[Mapping], *, digits: int) -> None:
    """``rows`` (dicts) as a CSV table at ``path``, written atomically (:func:`atomic_write`); the one table
    writer of the package's outputs.

    The columns are the union of the rows' keys, in the order first seen; a missing value is empty. Floats
    are written with ``digits`` significant digits (``%.{digits}g``): as many as the table's quantities
    resolve (12 keep 0.1 us of a clock offset of 1e5 s; 6 are the correlations' and angles' precision).
    Lines end with ``\n``. No rows: nothing is written.
    """
    if not rows:
        return
    stream = io.StringIO()
    writer = csv.DictWriter(stream, fieldnames=list(dict.fromkeys(k for row in rows for k in row)),
                            lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (f"{v:.{digits}g}" if isinstance(v, float) else v) for k, v in row.items()})
    atomic_write(path, [stream.getvalue().encode("utf-8")])


def _sync_folder(directory: Path) -> None:
    """fsync a folder so that a rename in it survives a crash (where the platform allows)."""
    try:
        handle = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(handle)
    except OSError:
        pass
    finally:
        os.close(handle)
