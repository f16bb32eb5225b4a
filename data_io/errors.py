"""Errors raised by the ``data_io`` readers and processors.

Every reader and processor in ``data_io`` reports bad input (a truncated file, a
field that is not a number, a NaN, a value outside the physical range of its
quantity, time stamps that do not increase or are not uniform, a checksum that
does not match) with :class:`DataFormatError`, so that a caller can catch one
exception type and the message tells a person where to look: which file, which
line (text files) or frame (sampled records), which field, and what was
expected there.

An argument of a public function or of the command line that is outside its
stated range (a negative duration, a NaN gain, a sample rate that would
allocate terabytes, a destination that is a symbolic link) is a
:class:`ParameterError`. Both are :class:`ValueError` subclasses; the ranges
are the named constants of :mod:`data_io.checks`.
"""

from __future__ import annotations

from os import PathLike

__all__ = ["DataFormatError", "ParameterError"]


class DataFormatError(ValueError):
    """Bad input data, located as precisely as the reader knows it.

    Subclasses :class:`ValueError` so code that already catches ``ValueError``
    keeps working.

    Args:
        message: What is wrong, in words (e.g. ``"checksum mismatch"``).
        file: The file the data came from, if any.
        line: 1-based line number in ``file`` (text formats).
        frame: 0-based sample / frame index (sampled data, arrays).
        field: Name of the offending field or column (e.g. ``"pitch"``).
        expected: What was expected instead (e.g. ``"a finite number"``).

    The keyword arguments are kept as attributes of the same names, and
    ``str(error)`` reads, for example::

        NBP1406_s330.txt, line 12, field 'pitch': could not parse 'x.1'
        (expected a decimal number)
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | PathLike | None = None,
        line: int | None = None,
        frame: int | None = None,
        field: str | None = None,
        expected: str | None = None,
    ) -> None:
        self.message = message
        self.file = None if file is None else str(file)
        self.line = line
        self.frame = frame
        self.field = field
        self.expected = expected
        super().__init__(self._compose())

    def _compose(self) -> str:
        where = []
        if self.file is not None:
            where.append(self.file)
        if self.line is not None:
            where.append(f"line {self.line}")
        if self.frame is not None:
            where.append(f"frame {self.frame}")
        if self.field is not None:
            where.append(f"field {self.field!r}")
        text = ", ".join(where)
        text = f"{text}: {self.message}" if text else self.message
        if self.expected is not None:
            text += f" (expected {self.expected})"
        return text

    def __reduce__(self):
        # Keep the keyword-only arguments through pickling (multiprocessing).
        return (
            _rebuild,
            (self.message, self.file, self.line, self.frame, self.field, self.expected),
        )


def _rebuild(message, file, line, frame, field, expected) -> DataFormatError:
    return DataFormatError(
        message, file=file, line=line, frame=frame, field=field, expected=expected
    )


class ParameterError(ValueError):
    """A function's or the command line's argument outside its stated range.

    Subclasses :class:`ValueError`. ``str(error)`` reads, for example::

        duration = -1.0 s: outside its range (expected a finite number of seconds > 0)

    Args:
        message: What is wrong, in words.
        name: The argument (e.g. ``"duration"``, ``"params.gravity"``).
        expected: Its range in words (e.g. ``"a finite number of seconds > 0"``).
    """

    def __init__(self, message: str, *, name: str | None = None, expected: str | None = None) -> None:
        self.message = message
        self.name = name
        self.expected = expected
        # a message that opens with the argument's name already says it ("side must be ..."): not twice
        text = message if name is None or message.startswith(f"{name} ") else f"{name}: {message}"
        if expected is not None:
            text += f" (expected {expected})"
        super().__init__(text)

    def __reduce__(self):
        return (_rebuild_parameter_error, (self.message, self.name, self.expected))


def _rebuild_parameter_error(message, name, expected) -> ParameterError:
    return ParameterError(message, name=name, expected=expected)
