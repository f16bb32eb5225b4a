"""The ``shipbalance-synth`` command: write a synthetic sea-trial study to a folder.

Usage: ``shipbalance-synth OUTPUT [options]`` (``--help`` lists them). By
default the thesis' study (8 subjects x 6 trials x 6 minutes,
:class:`data_io.synthetic.recipe.StudyRecipe`); ``--sample`` the bundled
sample's recipe (:data:`data_io.synthetic.sample.SAMPLE_RECIPE`); options
given change the recipe. The folder is written completely or not at all;
the same options give the same files. Bad input (an option outside its range, an
output folder that is a symbolic link or cannot be written) is one line
``shipbalance-synth: error: ...`` with exit status 2, before anything is simulated
(``--debug``: the traceback), as ``shipbalance``'s. Exit status 1 when a trial was
lost with its worker process (nothing is written then).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shlex
import sys
from pathlib import Path

from data_io.errors import ParameterError
from data_io.synthetic.recipe import (
    BALANCE_VARIANTS,
    MAX_DURATION,
    MAX_SEED,
    MAX_SUBJECTS,
    MAX_TRIALS_PER_SUBJECT,
    StudyRecipe,
)
from data_io.synthetic.study import COMPRESSIONS
from diagrams.main import _fail, _ranged, check_output_folder, run_reporting_errors
from diagrams.studies.synthetic.study import write_study

PROG = "shipbalance-synth"


class _Parser(argparse.ArgumentParser):
    """argparse, its errors as the one line every bad input gets."""

    def error(self, message):
        _fail(f"{message} (see {self.prog} --help)", prog=PROG)


def _whole(low: int, high: int):
    """An argparse ``type=``: a whole number in [low, high] (plain decimal digits)."""
    def convert(text):
        digits = text.strip().lstrip("+-")
        if not (digits.isascii() and digits.isdecimal()):
            raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number from {low} to {high}")
        value = int(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number from {low} to {high}")
        return value
    return convert

__all__ = ["main", "parser"]


def parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog=PROG,
        description="Write a synthetic sea-trial study (virtual subjects on a generated ship motion, every "
                    "recording of the thesis' chapter 3 in the instruments' formats, and the truth apart) to a "
                    "folder, completely or not at all. Reproducible from the seed.")
    p.add_argument("output", metavar="OUTPUT", help="the study's folder (must not exist unless --overwrite)")
    p.add_argument("--sample", action="store_true",
                   help="start from the bundled sample's recipe (2 subjects x 3 trials x 60 s, one on-model and "
                        "one off-model subject, recordings xz-compressed) instead of the thesis' study")
    p.add_argument("--subjects", type=_whole(1, MAX_SUBJECTS), help="number of subjects (default 8; --sample: 2)")
    p.add_argument("--trials", type=_whole(1, MAX_TRIALS_PER_SUBJECT),
                   help="trials per subject, orientations 0, 45, 90 deg cycled (default 6)")
    p.add_argument("--duration", type=_ranged(0.0, MAX_DURATION, "s", low_open=True),
                   help=f"seconds of every recording (default 360, at most {MAX_DURATION:g})")
    p.add_argument("--seed", type=_whole(0, MAX_SEED),
                   help="the seed every random draw derives from (default 2012; --sample: 348)")
    p.add_argument("--balance", choices=BALANCE_VARIANTS,
                   help="how the subjects balance: 'model' (the package's sensory controller), 'off_model' "
                        "(neural delay, motor noise, intrinsic damping) or 'mixed' (alternating); default model")
    p.add_argument("--jobs", type=_whole(1, 64), default=min(2, os.cpu_count() or 1),
                   help="worker processes, one subject each at a time (default: up to 2)")
    p.add_argument("--compress", choices=COMPRESSIONS,
                   help="store the recordings compressed (default none; --sample: xz)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--overwrite", action="store_true", help="replace OUTPUT once the new study is complete")
    p.add_argument("--debug", action="store_true", help="show the traceback of an error")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    return run_reporting_errors(lambda args: _run(args, argv), parser().parse_args(argv), PROG)


def _run(args, argv: list[str]) -> int:
    if args.sample:
        from data_io.synthetic.sample import SAMPLE_COMPRESSION, SAMPLE_RECIPE

        recipe, compress = SAMPLE_RECIPE, SAMPLE_COMPRESSION
    else:
        recipe, compress = StudyRecipe(), "none"
    changes = {name: value for name, value in (("subjects", args.subjects), ("trials_per_subject", args.trials),
                                               ("duration", args.duration), ("seed", args.seed),
                                               ("balance", args.balance)) if value is not None}
    recipe = dataclasses.replace(recipe, **changes)
    compress = args.compress or compress
    output = Path(args.output)
    if output.is_symlink():
        raise ParameterError(f"{args.output!r} is a symbolic link; the study is not written through links",
                             name="OUTPUT", expected="a new folder's name (or an existing folder with --overwrite)")
    try:
        check_output_folder(output)  # writable, before anything is simulated
    except ParameterError as error:
        raise ParameterError(error.message, name="OUTPUT", expected=error.expected) from None
    if output.exists() and not args.overwrite:
        raise ParameterError(f"{args.output!r} exists", name="OUTPUT",
                             expected="a new folder's name, or --overwrite to replace it once the new study is "
                                      "complete")
    command = f"{PROG} " + " ".join(shlex.quote(a) for a in argv)
    summary = write_study(output, recipe, jobs=args.jobs, compress=compress, progress=not args.no_progress,
                          overwrite=args.overwrite, command=command)
    retried = [s["subject"] for s in summary["subjects"] if s["attempt"]]
    if not summary["written"]:
        for lost in summary["lost"]:
            print(f"shipbalance-synth: {lost['subject']} trial {lost['trial']} lost with its worker: {lost['error']}",
                  file=sys.stderr)
        print(f"shipbalance-synth: {len(summary['lost'])} trials lost, nothing written to {args.output} "
              f"(tasks: {summary['tasks'].line()})", file=sys.stderr)
        return 1
    print(f"wrote {summary['trials']} trials of {recipe.subjects} subjects to {args.output} in "
          f"{summary['seconds']:.1f} s" + (f"; gains raised after falls for {', '.join(retried)}" if retried else "")
          + f"; tasks: {summary['tasks'].line()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
