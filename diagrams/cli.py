"""The ``shipbalance`` command: the study pipeline (:mod:`diagrams.studies.pipeline`) stage by stage.

Subcommands (``shipbalance SUBCOMMAND --help`` explains each option):

- ``process STUDY OUTPUT_DIR``: every trial's recordings on one clock, ship axes; writes ``processed.csv``
  (clock offsets, NAV offset, stomp, faulty AHRS fraction per trial);
- ``identify STUDY OUTPUT_DIR``: and each subject's mass, model and gains: ``subjects/<subject>.json``;
- ``simulate STUDY OUTPUT_DIR``: and each trial simulated on its recorded ship motion and compared with
  its recording: ``trials/<trial>.json`` and ``.npz``, ``trials.csv``, ``statistics.csv``, ``summary.txt``;
- ``stability STUDY OUTPUT_DIR``: the same with the closed loop linearized along each trial;
- ``study STUDY OUTPUT_DIR``: all of it and the Appendix C page of every trial (``pages/<trial>.png``, ``.pdf``);
- ``report OUTPUT_DIR``: the pages and the CSVs drawn again from an output folder's trial files;
- ``demo OUTPUT_DIR ...``: the sea-state demonstration of ``shipbalance-run`` (its options).

STUDY is a study folder laid out as the bundled sample (``trials.csv``, ``platform.json``, one folder
per trial, ``<subject>/nav``), or ``sample`` for the bundled sample sea trial. Outputs are written into
a temporary folder beside OUTPUT_DIR and moved in when complete; a rerun skips the trials whose files
are there unless ``--force``; a run killed at any point and run again ends as an uninterrupted one.
The last line counts the trials run, skipped, failed (bad recordings) and lost (their worker process
died, twice), and the pool's tasks (ok, failed, lost, retried after a worker died under them); exit
status 1 when any trial failed or was lost (``failed.csv`` names each, and a rerun runs them again). Bad
input is one line ``shipbalance: error: ...`` with exit status 2 (``--debug``: the traceback).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from diagrams.main import _fail, run_reporting_errors

PROG = "shipbalance"
#: run_pipeline's arguments by the options that set them (for its errors)
_OPTIONS = {"stability_interval": "--stability-interval", "delays": "--delay-step", "bootstrap": "--bootstrap",
            "workers": "--workers", "error_reference": "--error-reference"}


class _Parser(argparse.ArgumentParser):
    """argparse, its errors as the one line every bad input gets."""

    def error(self, message):
        _fail(f"{message} (see {self.prog} --help)", prog=PROG)


def _positive(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number > 0") from None
    if not (value > 0 and value < 3600):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number > 0 and < 3600")
    return value


def _count(low, high):
    def convert(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text!r}: expected {low} to {high}")
        return value
    return convert


def _parser() -> _Parser:
    from diagrams.studies.pipeline import ERROR_REFERENCES, STABILITY_INTERVAL

    parser = _Parser(prog=PROG, description=__doc__.split("\n\n")[0],
                     epilog="shipbalance SUBCOMMAND --help explains each subcommand's options")
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", parser_class=_Parser, required=True)
    helps = {"process": "put every trial's recordings on one clock, in ship axes",
             "identify": "process, then identify each subject's model and gains",
             "simulate": "identify, then simulate every trial on its recorded ship motion and compare",
             "stability": "simulate, then linearize the closed loop along every trial",
             "study": "everything, with the Appendix C page of every trial"}
    for name, text in helps.items():
        p = sub.add_parser(name, help=text, description=text + ". " + __doc__.split("\n\n")[2].replace("\n", " "))
        p.add_argument("study", metavar="STUDY", help="a study folder (the bundled sample's layout), or 'sample'")
        p.add_argument("output_dir", metavar="OUTPUT_DIR", type=Path, help="folder for the results (created)")
        p.add_argument("--workers", type=_count(1, 64), default=2,
                       help="processes of the pool that runs trials and subjects (default 2; 1: serial)")
        p.add_argument("--force", action="store_true", help="run finished trials again (default: skip them)")
        if name != "process":
            p.add_argument("--error-reference", choices=ERROR_REFERENCES, default="identified",
                           help="the controller's error reference: 'identified' (default) keeps the one "
                                "identification chooses by simulation, acceleration_vector where it cannot "
                                "choose; the others force that law")
            p.add_argument("--bootstrap", type=_count(0, 10000), default=200,
                           help="bootstrap resamples of the gains' 95%% intervals (default 200; 0: none)")
            p.add_argument("--delay-step", type=_positive, default=0.01, metavar="S",
                           help="s between the ankle delays scanned from 0 to 0.25 s (default 0.01)")
        if name in ("stability", "study"):
            p.add_argument("--stability-interval", type=_positive, default=STABILITY_INTERVAL, metavar="S",
                           help=f"s between linearizations along a trial (default {STABILITY_INTERVAL:g}, "
                                "the thesis' section 5.7)")
        p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
        p.add_argument("--debug", action="store_true", help="show the traceback of an error")
    p = sub.add_parser("report", help="draw the pages and CSVs again from an output folder",
                       description="Draw the Appendix C pages, trials.csv, statistics.csv and summary.txt "
                                   "again from OUTPUT_DIR/trials (written by simulate, stability or study).")
    p.add_argument("output_dir", metavar="OUTPUT_DIR", type=Path, help="an output folder of the pipeline")
    p.add_argument("--debug", action="store_true", help="show the traceback of an error")
    p = sub.add_parser("demo", help="the sea-state demonstration (shipbalance-run)", add_help=False,
                       description="the sea-state demonstration; its options are shipbalance-run's")
    p.add_argument("demo_args", nargs=argparse.REMAINDER, help="shipbalance-run's arguments (see its --help)")
    return parser


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["demo"]:
        from diagrams import main as demo
        return demo.main(argv[1:])
    return run_reporting_errors(_run, _parser().parse_args(argv), PROG)


def _run(args) -> int:
    import numpy as np

    from data_io.checks import check_count
    from data_io.errors import ParameterError
    from diagrams.studies import pipeline

    if args.command == "report":
        if not (args.output_dir / "trials").is_dir():
            raise ParameterError(f"{str(args.output_dir)!r} has no trials folder", name="OUTPUT_DIR",
                                 expected="a folder written by shipbalance simulate, stability or study")
        pipeline.rewrite_report(args.output_dir)
        sys.stdout.write((args.output_dir / "summary.txt").read_text())
        return 0
    study = pipeline.open_study(args.study)  # a bad folder is refused before anything runs
    delays = None
    if getattr(args, "delay_step", None):
        from sysid.identification import MAX_DELAYS  # the identification's own bound, before the grid is made
        check_count(0.25 / args.delay_step + 1, "--delay-step", MAX_DELAYS, what="ankle delays from 0 to 0.25 s",
                    limit_name="sysid.identification.MAX_DELAYS")
        delays = np.round(np.arange(0.0, 0.25 + 1e-9, args.delay_step), 10)
    try:
        outcome = pipeline.run_pipeline(
            study, args.output_dir, stage=args.command, workers=args.workers, force=args.force,
            error_reference=getattr(args, "error_reference", "identified"), bootstrap=getattr(args, "bootstrap", 0),
            delays=delays, stability_interval=getattr(args, "stability_interval", pipeline.STABILITY_INTERVAL),
            progress=not args.no_progress)
    except ParameterError as error:  # the function's argument by the option's name
        if error.name not in _OPTIONS:
            raise
        raise ParameterError(error.message, name=_OPTIONS[error.name], expected=error.expected) from None
    summary = args.output_dir / "summary.txt"
    if summary.is_file() and args.command in ("simulate", "stability", "study"):
        sys.stdout.write(summary.read_text())
    for failure in outcome["failed"]:
        sys.stderr.write(f"{PROG}: trial {failure.key} left out{' (worker lost)' if failure.lost else ''}: "
                         f"{failure.message}\n")
    lost = sum(f.lost for f in outcome["failed"])
    failed = (f", {len(outcome['failed']) - lost} failed, {lost} lost (failed.csv; a rerun runs them again)"
              if outcome["failed"] else "")
    sys.stdout.write(f"{len(outcome['trials'])} trials run, {len(outcome['skipped'])} skipped (finished; --force "
                     f"runs them again){failed}; tasks: {outcome['tasks'].line()}; results in {args.output_dir}\n")
    return 1 if outcome["failed"] or not outcome["tasks"].all_ok else 0


if __name__ == "__main__":
    raise SystemExit(main())
