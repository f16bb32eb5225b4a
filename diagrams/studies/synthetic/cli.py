"""The ``shipbalance-synth`` command: write a synthetic sea-trial study to a folder.

Usage: ``shipbalance-synth OUTPUT [options]`` (``--help`` lists them). By
default the thesis' study (8 subjects x 6 trials x 6 minutes,
:class:`data_io.synthetic.recipe.StudyRecipe`); ``--sample`` the bundled
sample's recipe (:data:`data_io.synthetic.sample.SAMPLE_RECIPE`); options
given change the recipe. The folder is written completely or not at all;
the same options give the same files. Exit status 1 when a trial was lost with
its worker process (nothing is written then).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shlex
import sys

from data_io.synthetic.recipe import BALANCE_VARIANTS, StudyRecipe
from data_io.synthetic.study import COMPRESSIONS
from diagrams.studies.synthetic.study import write_study

__all__ = ["main", "parser"]


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="shipbalance-synth",
        description="Write a synthetic sea-trial study (virtual subjects on a generated ship motion, every "
                    "recording of the thesis' chapter 3 in the instruments' formats, and the truth apart) to a "
                    "folder, completely or not at all. Reproducible from the seed.")
    p.add_argument("output", metavar="OUTPUT", help="the study's folder (must not exist unless --overwrite)")
    p.add_argument("--sample", action="store_true",
                   help="start from the bundled sample's recipe (2 subjects x 3 trials x 60 s, one on-model and "
                        "one off-model subject, recordings xz-compressed) instead of the thesis' study")
    p.add_argument("--subjects", type=int, help="number of subjects (default 8; --sample: 2)")
    p.add_argument("--trials", type=int, help="trials per subject, orientations 0, 45, 90 deg cycled (default 6)")
    p.add_argument("--duration", type=float, help="seconds of every recording (default 360)")
    p.add_argument("--seed", type=int, help="the seed every random draw derives from (default 2012; --sample: 348)")
    p.add_argument("--balance", choices=BALANCE_VARIANTS,
                   help="how the subjects balance: 'model' (the package's sensory controller), 'off_model' "
                        "(neural delay, motor noise, intrinsic damping) or 'mixed' (alternating); default model")
    p.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                   help="worker processes, one subject each at a time (default: up to 2)")
    p.add_argument("--compress", choices=COMPRESSIONS,
                   help="store the recordings compressed (default none; --sample: xz)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--overwrite", action="store_true", help="replace OUTPUT once the new study is complete")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.sample:
        from data_io.synthetic.sample import SAMPLE_COMPRESSION, SAMPLE_RECIPE

        recipe, compress = SAMPLE_RECIPE, SAMPLE_COMPRESSION
    else:
        recipe, compress = StudyRecipe(), "none"
    changes = {name: value for name, value in (("subjects", args.subjects), ("trials_per_subject", args.trials),
                                               ("duration", args.duration), ("seed", args.seed),
                                               ("balance", args.balance)) if value is not None}
    try:
        recipe = dataclasses.replace(recipe, **changes)
    except ValueError as error:
        print(f"shipbalance-synth: {error}", file=sys.stderr)
        return 2
    compress = args.compress or compress
    command = "shipbalance-synth " + " ".join(shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:]))
    try:
        summary = write_study(args.output, recipe, jobs=args.jobs, compress=compress, progress=not args.no_progress,
                              overwrite=args.overwrite, command=command)
    except FileExistsError as error:
        print(f"shipbalance-synth: {error}", file=sys.stderr)
        return 1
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
