"""The ``shipbalance`` command: every job of the package, one subcommand each.

::

    shipbalance process|identify|simulate|stability|study STUDY OUTPUT_DIR [options]   the study pipeline
    shipbalance report OUTPUT_DIR                           the pipeline's pages and tables drawn again
    shipbalance demo OUTPUT_DIR [options]                   the sea-state demonstration
    shipbalance sweep DEFINITION OUTPUT_DIR [options]       a sweep of trials from a TOML definition
    shipbalance synth OUTPUT [options]                      a synthetic sea-trial study written to a folder
    shipbalance validate [--full] [--table T]               the validation tables of section 4.5
    shipbalance atlas OUTPUT_DIR [options]                  an operability atlas of a ship (frequency domain)
    shipbalance plan [options]                              how wide a sea trial's gain intervals will be
    shipbalance --version

Only the parsing and the error policy are here: each subcommand's handler
turns its options into the arguments of the job's own function and calls it
(`sysid.pipeline.run_pipeline`, `diagrams.main.run_demo`,
`diagrams.studies.sweep.run_sweep`, `diagrams.studies.synthetic.study.write_study`,
`diagrams.studies.validation.run_all`, `diagrams.studies.atlas.run_atlas`, `sysid.planning.plan_trials`). The
module sits at the top of the
package's layers (``data_io`` <- ``diagrams`` <- ``sysid``) because the
pipeline identifies subjects with ``sysid``; nothing in ``diagrams`` imports it.

The old commands are aliases (`ALIASES`), each a function that calls `main`
with its subcommand first: ``shipbalance-run`` is ``shipbalance demo``,
``shipbalance-sweep`` is ``shipbalance sweep``, ``shipbalance-synth`` is
``shipbalance synth``. Their help and error lines name the program typed.

One error policy (`report_errors`): bad input (an option outside its range,
`ArgumentTypeError` from the range-checking types `number` and `whole`; the
package's `DataFormatError` and `ParameterError`; an `OSError`) is one line
``PROG: error: ...`` on stderr with exit status 2, before anything is
computed where it can be found then; ``--debug`` shows the traceback instead.
A run whose trials or cases failed or were lost exits 1; an interrupt 130; a
failure of the package itself 1, its type named on the one line.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import importlib.metadata
import os
import shlex
import sys
from pathlib import Path

import numpy as np

# The job modules are imported here, at the top: with them `shipbalance --help` takes about 1.4 s on two
# cores (Drake and numba are loaded by the pipeline's imports either way). The pipeline's and the sweep's
# functions are looked up in their modules when called (pipeline.run_pipeline, sweep.run_sweep), so that a
# test's stand-in set on the module is the one the command runs.
from data_io._files import check_output_folder
from data_io.checks import (DECK_POINT_LIMIT, MASS_RANGE, STATURE_RANGE, TIME_LIMIT, check_count, check_parameter,
                            parse_decimal)
from data_io.errors import DataFormatError, ParameterError
from data_io.scatter_diagram import iacs_north_atlantic, read_scatter_csv
from data_io.sea_state import PEAK_ENHANCEMENT_LIMIT, SPEED_LIMIT, DirectionalSpreading, SeaState, SmallShipParticulars
from data_io.ships import HULLS, resolve_ship
from data_io.ship_motion import ShipMotion
from data_io.synthetic.recipe import (BALANCE_VARIANTS, MAX_DURATION, MAX_SEED, MAX_SUBJECTS,
                                      MAX_TRIALS_PER_SUBJECT, StudyRecipe)
from data_io.synthetic.sample import SAMPLE_COMPRESSION, SAMPLE_RECIPE
from data_io.synthetic.study import COMPRESSIONS
from diagrams.main import run_demo
from diagrams.studies import atlas, sweep
from diagrams.studies.sweep import BACKENDS, Sweep
from diagrams.studies.synthetic.fall import SubjectFell
from diagrams.studies.synthetic.study import write_study
from diagrams.studies.validation import TABLES, run_all
from diagrams.parameters import human_like
from diagrams.systems.controllers import GAIN_LIMIT
from sysid import pipeline
from sysid.identification import MAX_DELAYS
from sysid.pipeline import CALIBRATION_REPLICATES, ERROR_REFERENCES, STABILITY_INTERVAL
from sysid.uncertainty import DRAWS, MAX_DRAWS
from sysid.planning import plan_trials, prior_person

__all__ = ["ALIASES", "Parser", "main", "number", "report_errors", "shipbalance_run", "shipbalance_sweep",
           "shipbalance_synth", "whole"]

PROG = "shipbalance"
#: The old commands, each the subcommand it runs.
ALIASES = {"shipbalance-run": "demo", "shipbalance-sweep": "sweep", "shipbalance-synth": "synth"}
#: Exit status of a run with failures (and of a failure of the package itself), of bad input (argparse's), of an
#: interrupt.
EXIT_FAILURE, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 1, 2, 130


# ---------------------------------------------------------------------------
# The error policy and the argument types
# ---------------------------------------------------------------------------


class CommandError(Exception):
    """Bad input a handler finds that is no argument of a job function (a missing optional package): exit 2."""


def fail(message, status: int = EXIT_BAD_INPUT, prog: str = PROG):
    """Write ``PROG: error: MESSAGE`` as one line on stderr and exit with `status`."""
    sys.stderr.write(f"{prog}: error: {' '.join(str(message).split())}\n")
    raise SystemExit(status)


def report_errors(handler, args, prog: str = PROG) -> int:
    """``handler(args)``, its bad input and failures reported as one line ``PROG: error: ...``.

    The package's input errors (`DataFormatError`, `ParameterError`, `CommandError`) and OS errors exit
    with `EXIT_BAD_INPUT`, an interrupt with `EXIT_INTERRUPTED`, anything else (a failure of the package
    itself) with `EXIT_FAILURE`. With ``args.debug`` nothing is caught: the traceback shows.
    """
    if args.debug:
        return handler(args)
    try:
        return handler(args)
    except (DataFormatError, ParameterError, CommandError) as error:
        fail(error, prog=prog)
    except OSError as error:
        where = f" {str(error.filename)!r}" if error.filename else ""
        fail(f"{error.strerror or error}{':' if where else ''}{where}", prog=prog)
    except KeyboardInterrupt:
        fail("interrupted", EXIT_INTERRUPTED, prog)
    except Exception as error:  # a failure of the package itself, not of the input
        fail(f"unexpected {type(error).__name__}: {error} (run with --debug for the traceback)", EXIT_FAILURE, prog)


class Parser(argparse.ArgumentParser):
    """argparse, its errors as the one line every bad input gets: ``PROG: error: ... (see PROG SUB --help)``.

    PROG is the program typed: the first word of this parser's prog (``shipbalance`` for ``shipbalance
    process``, ``shipbalance-run`` for the alias).
    """

    def error(self, message):
        fail(f"{message} (see {self.prog} --help)", prog=self.prog.split()[0])


def number(low: float, high: float, unit: str = "", *, low_open: bool = False, high_open: bool = False):
    """An argparse ``type=``: a plain decimal number (`data_io.checks.parse_decimal`: ``1_0`` is not one),
    finite, in [low, high] (an end excluded with low_open or high_open), as `data_io.checks.check_parameter`
    states it."""
    def convert(text):
        try:  # parse_decimal's None (not a plain decimal) is not a number to check_parameter either
            return check_parameter(parse_decimal(text), "value", low, high, unit, low_open=low_open,
                                   high_open=high_open)
        except ParameterError as error:
            raise argparse.ArgumentTypeError(f"{text!r}: expected {error.expected}") from None
    return convert


def whole(low: int, high: int | None = None):
    """An argparse ``type=``: a whole number in [low, high] (no upper bound when high is None), written in
    plain decimal digits with an optional sign."""
    expected = f"a whole number from {low} to {high}" if high is not None else f"a whole number >= {low}"

    def convert(text):
        digits = text.strip().lstrip("+-")
        if not (digits.isascii() and digits.isdecimal()):
            raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}")
        value = int(text)
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}")
        return value
    return convert


@contextlib.contextmanager
def _named_as_options(options: dict[str, str]):
    """A job function's `ParameterError` about one of `options`' arguments, renamed after its option."""
    try:
        yield
    except ParameterError as error:
        if error.name not in options:
            raise
        raise ParameterError(error.message, name=options[error.name], expected=error.expected) from None


# ---------------------------------------------------------------------------
# The parser
# ---------------------------------------------------------------------------

_STUDY_TEXT = ("STUDY is a study folder laid out as the bundled sample (trials.csv, platform.json, one folder per "
               "trial, <subject>/nav), or 'sample' for the bundled sample sea trial. Outputs are written into a "
               "temporary folder beside OUTPUT_DIR and moved in when complete; a rerun skips the trials whose "
               "files are there unless --force; a run killed at any point and run again ends as an uninterrupted "
               "one. The last line counts the trials run, skipped, failed (bad recordings) and lost (their worker "
               "process died, twice), and the pool's tasks (ok, failed, lost, retried after a worker died under "
               "them); exit status 1 when any trial failed or was lost (failed.csv names each, and a rerun runs "
               "them again), 2 for bad input.")
_STAGES = {"process": "put every trial's recordings on one clock, in ship axes (processed.csv)",
           "identify": "process, then identify each subject's model and gains (subjects/<subject>.json)",
           "simulate": "identify, then simulate every trial on its recorded ship motion and compare (trials/, "
                       "trials.csv, statistics.csv, summary.txt)",
           "stability": "simulate, with the closed loop linearized along every trial",
           "study": "everything, with the Appendix C page of every trial (pages/<trial>.png, .pdf)"}
#: run_pipeline's arguments by the options that set them (for its errors)
_PIPELINE_OPTIONS = {"stability_interval": "--stability-interval", "delays": "--delay-step",
                     "bootstrap": "--bootstrap", "workers": "--workers", "error_reference": "--error-reference",
                     "calibrate": "--calibrate", "draws": "--draws", "count": "--draws"}


def _version() -> str:
    try:
        return importlib.metadata.version("shipbalance")
    except importlib.metadata.PackageNotFoundError:
        return "unknown (not installed)"


def _add_ship_options(p, *, recorded: bool) -> None:
    """--hull, --rao (and for the sweep --ship-motion): what moves the deck (data_io.ships)."""
    group = p.add_mutually_exclusive_group()
    group.add_argument("--hull", choices=HULLS, default=None,
                       help="a parametric hull whose RAOs Capytaine computes (cached; needs the hull extra)")
    group.add_argument("--rao", type=Path, default=None, metavar="FILE",
                       help="an RAO file: Capytaine netCDF (.nc), WAMIT (.4) or the documented CSV (.csv)")
    if recorded:
        group.add_argument("--ship-motion", type=Path, default=None, metavar="FILE",
                           help="a recorded ship motion (CSV) for every case instead of a generated one")


def _ship_spec(args) -> str | None:
    """The ship specification the options name (data_io.ships), or None."""
    if getattr(args, "hull", None):
        return f"hull:{args.hull}"
    if getattr(args, "rao", None) is not None:
        return f"rao:{args.rao}"
    if getattr(args, "generic", False):
        return "generic"
    return None


def build_parser(prog: str = PROG) -> Parser:
    """The parser of every subcommand. `prog` is the program typed: for an alias, its subcommand's parser
    takes the alias' name (``shipbalance-run --help`` reads ``usage: shipbalance-run ...``)."""
    parser = Parser(prog=prog, description="Simulate a person standing on a moving ship deck and process "
                                           "sea-trial recordings: every job is a subcommand.",
                    epilog="shipbalance SUBCOMMAND --help explains each subcommand's options. Aliases: "
                           + ", ".join(f"{alias} = shipbalance {name}" for alias, name in ALIASES.items()) + ".")
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", parser_class=Parser, required=True)

    def add(name, handler, help_text, description):
        alias = next((a for a, n in ALIASES.items() if n == name), None)
        p = sub.add_parser(name, help=help_text, description=description,
                           prog=prog if alias == prog else f"{prog} {name}")
        p.set_defaults(handler=handler)
        return p

    for name, text in _STAGES.items():
        p = add(name, _pipeline, text, f"{text[0].upper()}{text[1:]}. {_STUDY_TEXT}")
        p.add_argument("study", metavar="STUDY", help="a study folder (the bundled sample's layout), or 'sample'")
        p.add_argument("output_dir", metavar="OUTPUT_DIR", type=Path, help="folder for the results (created)")
        p.add_argument("--workers", type=whole(1, 64), default=2,
                       help="processes of the pool that runs trials and subjects (default 2; 1: serial)")
        p.add_argument("--force", action="store_true", help="run finished trials again (default: skip them)")
        if name != "process":
            p.add_argument("--error-reference", choices=ERROR_REFERENCES, default="identified",
                           help="the controller's error reference: 'identified' (default) keeps the one "
                                "identification chooses by simulation, acceleration_vector where it cannot "
                                "choose; the others force that law (weighted: e = theta - w phi, the "
                                "acceleration vector's weight w fitted with the gains)")
            p.add_argument("--bootstrap", type=whole(0, 10000), default=200,
                           help="bootstrap resamples of the gains' 95%% intervals (default 200; 0: none)")
            p.add_argument("--calibrate", type=whole(0, 1000), default=CALIBRATION_REPLICATES, metavar="N",
                           help="resimulations of each subject's calibrated 95%% intervals (the parametric "
                                f"bootstrap by simulation; default {CALIBRATION_REPLICATES}; 0: the block "
                                "bootstrap's, which under-cover)")
            p.add_argument("--draws", type=whole(0, MAX_DRAWS), default=DRAWS, metavar="N",
                           help=f"draws of each subject's gains every trial is simulated with, for the bands "
                                f"(default {DRAWS}; 0: none)")
            p.add_argument("--delay-step", type=number(0.0, 3600.0, "s", low_open=True, high_open=True),
                           default=0.01, metavar="S",
                           help="s between the ankle delays scanned from 0 to 0.25 s (default 0.01)")
        if name in ("simulate", "stability", "study"):
            p.add_argument("--osim", action="store_true",
                           help="also write each simulated trial as OpenSim files in OUTPUT_DIR/opensim/: the model "
                                "(.osim), its coordinates (.mot), markers (.trc) and the deck's reaction as "
                                "external loads (_deck_reaction.mot and .xml)")
            p.add_argument("--html", action="store_true",
                           help="also write each simulated trial's Meshcat animation as one standalone page, "
                                "OUTPUT_DIR/html/TRIAL.html")
        if name in ("stability", "study"):
            p.add_argument("--stability-interval", type=number(0.0, 3600.0, "s", low_open=True, high_open=True),
                           default=STABILITY_INTERVAL, metavar="S",
                           help=f"s between linearizations along a trial (default {STABILITY_INTERVAL:g}, "
                                "the thesis' section 5.7)")
        p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")

    p = add("report", _report, "draw the pages and CSVs again from an output folder",
            "Draw the Appendix C pages, trials.csv, statistics.csv and summary.txt again from OUTPUT_DIR/trials "
            "(written by simulate, stability or study).")
    p.add_argument("output_dir", metavar="OUTPUT_DIR", type=Path, help="an output folder of the pipeline")

    p = add("demo", _demo, "the sea-state demonstration (alias shipbalance-run)",
            "The sea-state demonstration: a human-like person standing at 0, 45 and 90 degrees on the bundled, "
            "sea-trial-like 6-minute ship motion, with both error references of the sensory controller; writes "
            "the CoM-angle and ankle-moment plots (Figures 5.10 and 5.11) and summary.txt (the Pearson "
            "correlations, falls, largest CoM angles, RMS ankle moments) to OUTPUT_DIR, all or nothing. Bad input "
            "is one line with exit status 2, before anything is simulated.")
    p.add_argument("output_dir", metavar="OUTPUT_DIR", type=Path, help="folder for the plots and summary (created)")
    p.add_argument("--ship-motion", type=Path, default=None,
                   help="ship-motion CSV (data_io.ship_motion format); default: the bundled sample")
    p.add_argument("--duration", type=number(0.0, TIME_LIMIT, "s", low_open=True), default=None,
                   help="seconds to simulate, > 0 (default: all of the motion)")
    p.add_argument("--height", type=number(*STATURE_RANGE, "m"), default=1.75,
                   help=f"stature, m ({STATURE_RANGE[0]:g} to {STATURE_RANGE[1]:g}; default 1.75)")
    p.add_argument("--mass", type=number(*MASS_RANGE, "kg"), default=78.0,
                   help=f"body mass, kg ({MASS_RANGE[0]:g} to {MASS_RANGE[1]:g}; default 78)")
    p.add_argument("--gain", type=number(-GAIN_LIMIT, GAIN_LIMIT, "N m/rad"), default=950.0,
                   help="roll and pitch gains k1 = k2, N m/rad (default 950)")
    p.add_argument("--meshcat", action="store_true",
                   help="show a trial in Meshcat (URL printed) and write it to OUTPUT_DIR/meshcat_trial.html")
    _add_ship_options(p, recorded=False)
    p.add_argument("--generic", action="store_true",
                   help="generate the motion from the sea state through the generic small ship's RAOs")
    p.add_argument("--significant-wave-height", type=number(0.0, 30.0, "m"), default=2.0,
                   help="Hs of the generated motion, m (default 2)")
    p.add_argument("--peak-period", type=number(1.0, 60.0, "s"), default=8.0,
                   help="Tp of the generated motion, s (default 8)")
    p.add_argument("--heading-deg", type=number(-360.0, 360.0, "deg"), default=90.0,
                   help="waves relative to the ship, degrees: 0 following, 90 from port, 180 head seas (default 90)")
    p.add_argument("--speed", type=number(-50.0, 50.0, "m/s"), default=0.0, help="ship speed, m/s (default 0)")
    p.add_argument("--deck-point", type=number(-1000.0, 1000.0, "m"), nargs=3, default=(0.0, 0.0, 0.0),
                   metavar=("X", "Y", "Z"), help="where the person stands, m, ship frame from the RAO reference "
                                                "point (X bow, Y port, Z up; default 0 0 0)")
    p.add_argument("--seed", type=whole(0, 2**31 - 1), default=0, help="random wave phases (default 0)")
    p.add_argument("--spreading", type=number(0.5, 100.0), default=None, metavar="S",
                   help="a short-crested sea, cos-2s spreading with this s (1-2 wind sea, 10-25 swell); "
                        "default long-crested")

    p = add("sweep", _sweep, "a sweep of sea trials from a TOML definition (alias shipbalance-sweep)",
            "Run a sweep of sea trials (diagrams.studies.sweep) defined in a TOML file: every case not finished "
            "yet in OUTPUT_DIR is run and stored in OUTPUT_DIR/cases/, and the table of all cases is written to "
            "OUTPUT_DIR/results.parquet and results.csv. The definition has a [base] table of SweepCase fields "
            "and an [axes] table, name -> list of values, expanded as a full factorial; see "
            "diagrams/studies/data/example_sweep.toml. Exit status: 0 when every case ran, 1 when some case "
            "failed or was lost with its worker (its row holds the error; a rerun runs lost cases again), 2 for "
            "bad input.")
    p.add_argument("definition", type=Path, help="the sweep definition, a TOML file")
    p.add_argument("output_dir", type=Path,
                   help="folder for cases/<id>.npz, cases/<id>.json and the results table (created; cases "
                        "finished there before are skipped)")
    p.add_argument("--backend", choices=BACKENDS, default="dask",
                   help="where the cases run: dask (default; a local cluster unless --scheduler), processes (a "
                        "process pool on this machine) or serial (this process)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="address of a running Dask scheduler (tcp://host:8786) whose workers run the cases; "
                        "default: start a local cluster of --workers processes")
    p.add_argument("--workers", type=whole(1), default=2,
                   help="worker processes of the local cluster or the process pool (default 2; ignored with "
                        "--scheduler and --backend serial)")
    p.add_argument("--rerun", action="store_true", help="run the cases finished before again")
    p.add_argument("--no-progress", action="store_true",
                   help="print no progress bar, dashboard address or summary to stderr")
    _add_ship_options(p, recorded=True)

    p = add("synth", _synth, "write a synthetic sea-trial study to a folder (alias shipbalance-synth)",
            "Write a synthetic sea-trial study (virtual subjects on a generated ship motion, every recording of "
            "the thesis' chapter 3 in the instruments' formats, and the truth apart) to a folder, completely or "
            "not at all. By default the thesis' study (8 subjects x 6 trials x 6 minutes); --sample the bundled "
            "sample's recipe; options given change the recipe. Reproducible from the seed. Exit status 1 when a "
            "trial was lost with its worker process or a subject fell in every attempt (nothing is written then), "
            "2 for bad input.")
    p.add_argument("output", metavar="OUTPUT", help="the study's folder (must not exist unless --overwrite)")
    p.add_argument("--sample", action="store_true",
                   help="start from the bundled sample's recipe (4 subjects x 3 trials x 60 s: one on-model, one "
                        "off-model and two independent persons, recordings xz-compressed) instead of the thesis' "
                        "study")
    p.add_argument("--subjects", type=whole(1, MAX_SUBJECTS), help="number of subjects (default 8; --sample: 4)")
    p.add_argument("--independent", type=_subject_numbers, metavar="N[,N...]",
                   help="the subjects (numbers from 1) who are independent virtual persons: a Drake MultibodyPlant "
                        "of eleven bodies in contact with the deck, balanced by Peterka's independent-channel "
                        "model, sharing nothing with the fitted model ('none' for none; default none; --sample: "
                        "3,4)")
    p.add_argument("--trials", type=whole(1, MAX_TRIALS_PER_SUBJECT),
                   help="trials per subject, standing directions 0, 45, 90 deg cycled (default 6)")
    p.add_argument("--duration", type=number(0.0, MAX_DURATION, "s", low_open=True),
                   help=f"seconds of every recording (default 360, at most {MAX_DURATION:g})")
    p.add_argument("--seed", type=whole(0, MAX_SEED),
                   help="the seed every random draw derives from (default 2012; --sample: 348)")
    p.add_argument("--balance", choices=BALANCE_VARIANTS,
                   help="how the subjects balance: 'model' (the package's sensory controller), 'off_model' "
                        "(neural delay, motor noise, intrinsic damping) or 'mixed' (alternating); default model")
    p.add_argument("--jobs", type=whole(1, 64), default=min(2, os.cpu_count() or 1),
                   help="worker processes, one subject each at a time (default: up to 2)")
    p.add_argument("--compress", choices=COMPRESSIONS,
                   help="store the recordings compressed (default none; --sample: xz)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--overwrite", action="store_true", help="replace OUTPUT once the new study is complete")

    p = add("validate", _validate, "print the validation tables of thesis section 4.5",
            "Print the validation tables of thesis section 4.5 (Tables 4.2-4.7): the four-link model against "
            "GRM3D, PSM3D, CARTIP and the MultibodyPlant twin, the NRMSE of eq. 4.68 per quantity; short records "
            "unless --full.")
    p.add_argument("--full", action="store_true", help="thesis-length records (40-minute Test 4)")
    p.add_argument("--table", action="append", choices=TABLES,
                   help="a table to print (4.3 prints 4.3 and 4.4); repeatable; default all")

    p = add("atlas", _atlas, "an operability atlas of a ship: MII rates in the frequency domain",
            "The operability atlas (diagrams.studies.atlas): each person's closed loop linearized about standing, "
            "its transfer functions from the deck's motion to the centre of force at the sole combined with the "
            "ship's RAOs (the generic small ship, --hull or --rao) and every sea state of a scatter diagram; the MII rate (Rice's rate of the "
            "CoF leaving the base of support) and Graham's beside it, and the operability (percent of time at or "
            "below the criterion) per person, deck point, heading and speed. Writes atlas_cells.parquet, "
            "atlas_operability.parquet, summary.txt and a deck-plan heat map and polar plot per person to "
            "OUTPUT_DIR, all or nothing. The rates are linear: see the summary's warnings.")
    p.add_argument("output_dir", metavar="OUTPUT_DIR", type=Path, help="folder for the atlas (created)")
    p.add_argument("--scatter", type=Path, default=None, metavar="CSV",
                   help="a scatter diagram CSV (data_io/data/scatter/README.md); default IACS Rec. 34 North Atlantic")
    p.add_argument("--peak-enhancement", type=number(1.0, PEAK_ENHANCEMENT_LIMIT), default=1.0, metavar="GAMMA",
                   help="JONSWAP gamma of the scatter diagram's sea states (default 1, Pierson-Moskowitz)")
    p.add_argument("--crew", type=Path, default=None, metavar="FOLDER",
                   help="a study's subjects folder (subjects/*.json of shipbalance identify); default three persons "
                        "1.60/1.75/1.90 m")
    p.add_argument("--deck-point", action="append", type=_deck_point, metavar="X,Y,Z", dest="deck_points",
                   help="a deck point, m, ship frame from the RAO origin (X bow, Y port, Z up); repeatable; "
                        "default 15 points X -30..30, Y -4..4, 4 m up")
    p.add_argument("--headings", type=whole(1, 360), default=12, metavar="N",
                   help="headings every 360/N degrees from following seas (default 12)")
    p.add_argument("--speed", action="append", type=number(-SPEED_LIMIT, SPEED_LIMIT, "m/s"), dest="speeds",
                   metavar="U", help="ship speed, m/s; repeatable (default 0, 5 and 10)")
    p.add_argument("--criterion", type=number(0.0, 1000.0, "MII/min", low_open=True), default=1.0,
                   help="MIIs per minute an operable cell may have (default 1, NATO STANAG 4154)")
    p.add_argument("--spreading", type=number(0.0, 1000.0), default=0.0, metavar="S",
                   help="cos^2s spreading exponent of short-crested seas (default 0: long-crested)")
    p.add_argument("--no-figures", action="store_true", help="write the tables and summary only")
    _add_ship_options(p, recorded=False)
    p = add("plan", _plan, "how wide a sea trial's gain intervals will be, and how many minutes give +/-10 %%",
            "Plan a sea trial (sysid.planning.plan_trials): a prior person (stature, mass, gains as a factor of "
            "their m g h, rate factor, error reference, ankle delay, motor noise) is simulated on the ship motion "
            "(a recording, --ship-motion, or a sea state at a deck point) for --trials trials of --trial-length "
            "s, --replicates times with fresh noise, and identified as the data would be; prints the gains' "
            "expected 95 %% half-widths and the minutes of trials for --target. Bad input is one line with exit "
            "status 2, before anything is simulated.")
    p.add_argument("--ship-motion", type=Path, default=None,
                   help="ship-motion CSV (data_io.ship_motion format) at the deck point; default: a sea state")
    p.add_argument("--significant-wave-height", type=number(0.0, 15.0, "m", low_open=True), default=2.0, metavar="M",
                   help="sea state's significant wave height, m (default 2)")
    p.add_argument("--peak-period", type=number(2.0, 25.0, "s"), default=9.0, metavar="S",
                   help="sea state's peak period, s (default 9)")
    p.add_argument("--speed", type=number(0.0, 15.0, "m/s"), default=3.0, metavar="M_S", help="ship speed (default 3)")
    p.add_argument("--heading-deg", "--heading", type=number(0.0, 360.0, "deg"), default=120.0, metavar="DEG",
                   help="wave heading relative to the bow, deg (180: head seas; default 120; --heading is its "
                        "earlier name)")
    p.add_argument("--deck-point", type=number(-200.0, 200.0, "m"), nargs=3, default=(0.0, 0.0, 1.5),
                   metavar=("X", "Y", "Z"), help="the person's ankle point in ship axes, m (default 0 0 1.5)")
    p.add_argument("--height", type=number(*STATURE_RANGE, "m"), default=1.75, help="stature, m (default 1.75)")
    p.add_argument("--mass", type=number(*MASS_RANGE, "kg"), default=78.0, help="body mass, kg (default 78)")
    p.add_argument("--direction-deg", "--direction", type=number(-360.0, 360.0, "deg"), default=0.0, metavar="DEG",
                   help="standing direction about the deck normal from the bow, deg, 90 faces port (default 0; "
                        "--direction is its earlier name)")
    p.add_argument("--gain-factor", type=number(1.0, 50.0, "", low_open=True), default=2.5,
                   help="prior gains k1 = k2 as a factor of m g h (default 2.5)")
    p.add_argument("--rate-factor", type=number(0.0, 2.0, "s"), default=0.2, help="prior rate factor, s (default 0.2)")
    p.add_argument("--error-reference", choices=("acceleration_vector", "ship_vertical"),
                   default="acceleration_vector", help="prior error reference (default acceleration_vector)")
    p.add_argument("--delay", type=number(0.0, 0.25, "s"), default=0.1, help="prior ankle delay, s (default 0.1)")
    p.add_argument("--motor-noise", type=number(0.0, 50.0, "N m"), default=2.0,
                   help="prior motor noise at the ankle, N m RMS (default 2)")
    p.add_argument("--trial-length", type=number(20.0, 3600.0, "s"), default=120.0, metavar="S",
                   help="s of one trial (default 120)")
    p.add_argument("--trials", type=whole(1, 99), default=2, help="trials per identification (default 2)")
    p.add_argument("--replicates", type=whole(2, 200), default=4, help="identifications simulated (default 4)")
    p.add_argument("--target", type=number(0.0, 1.0, "", low_open=True), default=0.10,
                   help="the half-width asked for, a fraction of the gain (default 0.10)")
    p.add_argument("--seed", type=whole(0, MAX_SEED), default=0, help="seed of the noise draws (default 0)")

    for p in sub.choices.values():
        p.add_argument("--debug", action="store_true", help="show the traceback of an error")
    return parser


def main(argv=None, *, prog: str = PROG) -> int:
    """``shipbalance SUBCOMMAND ...`` (`prog`: the program typed, an alias' name when called by one)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser(prog).parse_args(argv)
    args.program = prog
    args.arguments = argv[1:]  # as typed after the subcommand (the top level takes no option that runs)
    return report_errors(args.handler, args, prog)


def _alias(name: str, argv) -> int:
    return main([ALIASES[name], *(sys.argv[1:] if argv is None else argv)], prog=name)


def shipbalance_run(argv=None) -> int:
    """``shipbalance-run``: ``shipbalance demo``."""
    return _alias("shipbalance-run", argv)


def shipbalance_sweep(argv=None) -> int:
    """``shipbalance-sweep``: ``shipbalance sweep``."""
    return _alias("shipbalance-sweep", argv)


def shipbalance_synth(argv=None) -> int:
    """``shipbalance-synth``: ``shipbalance synth``."""
    return _alias("shipbalance-synth", argv)


# ---------------------------------------------------------------------------
# The handlers: options in, the job's function called, its outcome printed
# ---------------------------------------------------------------------------


def _pipeline(args) -> int:
    study = pipeline.open_study(args.study)  # a bad folder is refused before anything runs
    delays = None
    if getattr(args, "delay_step", None):
        # the identification's own bound, before the grid is made
        check_count(0.25 / args.delay_step + 1, "--delay-step", MAX_DELAYS, what="ankle delays from 0 to 0.25 s",
                    limit_name="sysid.identification.MAX_DELAYS")
        delays = np.round(np.arange(0.0, 0.25 + 1e-9, args.delay_step), 10)
    with _named_as_options(_PIPELINE_OPTIONS):
        outcome = pipeline.run_pipeline(
            study, args.output_dir, stage=args.command, workers=args.workers, force=args.force,
            error_reference=getattr(args, "error_reference", "identified"), bootstrap=getattr(args, "bootstrap", 0),
            delays=delays, stability_interval=getattr(args, "stability_interval", STABILITY_INTERVAL),
            progress=not args.no_progress, calibrate=getattr(args, "calibrate", 0), draws=getattr(args, "draws", 0),
            exports=tuple(e for e, flag in (("opensim", "osim"), ("html", "html")) if getattr(args, flag, False)))
    summary = args.output_dir / "summary.txt"
    if summary.is_file() and args.command in ("simulate", "stability", "study"):
        sys.stdout.write(summary.read_text())
    for failure in outcome["failed"]:
        sys.stderr.write(f"{args.program}: trial {failure.key} left out{' (worker lost)' if failure.lost else ''}: "
                         f"{failure.message}\n")
    lost = sum(f.lost for f in outcome["failed"])
    failed = (f", {len(outcome['failed']) - lost} failed, {lost} lost (failed.csv; a rerun runs them again)"
              if outcome["failed"] else "")
    sys.stdout.write(f"{len(outcome['trials'])} trials run, {len(outcome['skipped'])} skipped (finished; --force "
                     f"runs them again){failed}; tasks: {outcome['tasks'].line()}; results in {args.output_dir}\n")
    return EXIT_FAILURE if outcome["failed"] or not outcome["tasks"].all_ok else 0


def _report(args) -> int:
    if not (args.output_dir / "trials").is_dir():
        raise ParameterError(f"{str(args.output_dir)!r} has no trials folder", name="OUTPUT_DIR",
                             expected="a folder written by shipbalance simulate, stability or study")
    pipeline.rewrite_report(args.output_dir)
    sys.stdout.write((args.output_dir / "summary.txt").read_text())
    return 0


def _demo(args) -> int:
    ship = _ship_spec(args)
    if ship is not None and args.ship_motion is not None:
        raise ParameterError("--ship-motion and a ship to generate the motion: give one", name="--ship-motion",
                             expected="--ship-motion FILE, or --hull, --rao or --generic")
    if args.hull is not None and args.generic:
        raise ParameterError("--hull and --generic: give one", name="--generic", expected="one ship")
    spreading = None if args.spreading is None else DirectionalSpreading(args.spreading)
    with _named_as_options({"ship_motion": "--ship-motion", "duration": "--duration", "ship": "--rao",
                            "heading": "--heading-deg", "speed": "--speed", "deck_point": "--deck-point",
                            "significant_wave_height": "--significant-wave-height", "peak_period": "--peak-period"}):
        sea = SeaState(significant_wave_height=args.significant_wave_height, peak_period=args.peak_period)
        run_demo(args.output_dir, ship_motion=args.ship_motion, duration=args.duration, height=args.height,
                 mass=args.mass, gain=args.gain, meshcat=args.meshcat, ship=ship, sea_state=sea,
                 heading=np.radians(args.heading_deg), speed=args.speed, deck_point=tuple(args.deck_point),
                 seed=args.seed, spreading=spreading)
    return 0


def _sweep(args) -> int:
    if args.scheduler is not None and args.backend != "dask":
        raise ParameterError(f"--scheduler needs --backend dask, not {args.backend}", name="--scheduler")
    if args.output_dir.exists() and not args.output_dir.is_dir():
        raise ParameterError(f"{str(args.output_dir)!r} exists and is not a folder", name="OUTPUT_DIR",
                             expected="a folder, or a name for a new one")
    definition = Sweep.from_toml(args.definition)
    ship = _ship_spec(args) or (None if args.ship_motion is None else f"motion:{args.ship_motion}")
    if ship is not None:
        if "ship" in definition.axes:
            raise ParameterError("the definition sweeps the ship already ([axes] ship)", name="--hull",
                                 expected="--hull, --rao or --ship-motion only for a definition without a ship axis")
        definition = Sweep(base=dataclasses.replace(definition.base, ship=ship), axes=definition.axes)
    try:
        run = sweep.run_sweep(definition, args.output_dir, backend=args.backend, scheduler=args.scheduler,
                        workers=args.workers, progress=not args.no_progress, rerun=args.rerun)
    except ImportError as error:  # the sweep extra is not installed: this environment, not the package
        raise CommandError(f"{error.name or error} is missing: python3 -m pip install 'dask[distributed]' "
                           "pyarrow tqdm") from error
    print(f"{run.summary()} ({run.ran} run now, {run.skipped} finished before); table in "
          f"{args.output_dir / 'results.parquet'} and results.csv")
    return EXIT_FAILURE if run.failed or run.lost else 0


def _plan(args) -> int:
    params = human_like(args.height, args.mass, direction=float(np.radians(args.direction_deg)))
    person = prior_person(params, gain_factor=args.gain_factor, rate_factor=args.rate_factor,
                          error_reference=args.error_reference, neural_delay=args.delay,
                          motor_noise=args.motor_noise)
    if args.ship_motion is not None:
        motion = ShipMotion.load_csv(args.ship_motion)
        where = f"the recording {str(args.ship_motion)!r}"
    else:
        motion = dict(significant_wave_height=args.significant_wave_height, peak_period=args.peak_period,
                      speed=args.speed, heading=float(np.radians(args.heading_deg)), seed=args.seed,
                      deck_point=tuple(args.deck_point))
        where = (f"Hs {args.significant_wave_height:g} m, Tp {args.peak_period:g} s, {args.speed:g} m/s, waves at "
                 f"{args.heading_deg:g} deg, deck point {' '.join(f'{x:g}' for x in args.deck_point)} m")
    with _named_as_options({"trial_length": "--trial-length", "target": "--target", "ship_motion": "--ship-motion",
                            "person": "--gain-factor"}):
        plan = plan_trials(motion, person, args.trial_length, trials=args.trials, replicates=args.replicates,
                           target=args.target, seed=args.seed)
    print(f"plan: {args.trials} x {args.trial_length:g} s on {where}; prior {args.mass:g} kg, {args.height:g} m, "
          f"{args.gain_factor:g} m g h, {args.error_reference}, {1e3 * args.delay:g} ms, {args.motor_noise:g} N m")
    for g in ("roll_gain", "pitch_gain"):
        print(f"{g}: 95 % interval +/-{100 * plan.half_width[g]:.1f} %; {plan.minutes_for[g]:.1f} min of trials for "
              f"+/-{100 * plan.target:g} %")
    print(f"from {plan.replicates} simulated identifications ({plan.falls} fell)")
    return 0


def _subject_numbers(text: str) -> tuple[int, ...]:
    """``--independent``'s value: subject numbers separated by commas, or ``none``."""
    if text.strip().lower() == "none":
        return ()
    try:
        numbers = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected subject numbers separated by commas, "
                                         "e.g. 3,4 (or none)") from None
    if any(n < 1 or n > MAX_SUBJECTS for n in numbers):
        raise argparse.ArgumentTypeError(f"{text!r}: subject numbers run from 1 to {MAX_SUBJECTS}")
    return numbers


def _synth(args) -> int:
    if args.sample:
        recipe, compress = SAMPLE_RECIPE, SAMPLE_COMPRESSION
    else:
        recipe, compress = StudyRecipe(), "none"
    changes = {name: value for name, value in (("subjects", args.subjects), ("trials_per_subject", args.trials),
                                               ("duration", args.duration), ("seed", args.seed),
                                               ("balance", args.balance)) if value is not None}
    if args.independent is not None:
        changes["independent_subjects"] = args.independent
    elif args.subjects is not None:  # the recipe's independent subjects that are still there
        changes["independent_subjects"] = tuple(i for i in recipe.independent_subjects if i <= args.subjects)
    recipe = dataclasses.replace(recipe, **changes)
    compress = args.compress or compress
    output = Path(args.output)
    if output.is_symlink():
        raise ParameterError(f"{args.output!r} is a symbolic link; the study is not written through links",
                             name="OUTPUT", expected="a new folder's name (or an existing folder with --overwrite)")
    check_output_folder(output, name="OUTPUT")  # writable, before anything is simulated
    if output.exists() and not args.overwrite:
        raise ParameterError(f"{args.output!r} exists", name="OUTPUT",
                             expected="a new folder's name, or --overwrite to replace it once the new study is "
                                      "complete")
    typed = args.program if args.program in ALIASES else f"{args.program} synth"
    command = f"{typed} " + " ".join(shlex.quote(a) for a in args.arguments)
    try:
        summary = write_study(output, recipe, jobs=args.jobs, compress=compress, progress=not args.no_progress,
                              overwrite=args.overwrite, command=command)
    except SubjectFell as error:  # a subject who cannot stand in the drawn sea, every attempt: no study
        print(f"{args.program}: {error}; nothing written to {args.output} (the seed's person cannot stand in its "
              f"sea: another --seed draws other persons and seas)", file=sys.stderr)
        return EXIT_FAILURE
    retried = [s["subject"] for s in summary["subjects"] if s["attempt"]]
    if not summary["written"]:
        for lost in summary["lost"]:
            print(f"{args.program}: {lost['subject']} trial {lost['trial']} lost with its worker: {lost['error']}",
                  file=sys.stderr)
        print(f"{args.program}: {len(summary['lost'])} trials lost, nothing written to {args.output} "
              f"(tasks: {summary['tasks'].line()})", file=sys.stderr)
        return EXIT_FAILURE
    print(f"wrote {summary['trials']} trials of {recipe.subjects} subjects to {args.output} in "
          f"{summary['seconds']:.1f} s" + (f"; gains raised after falls for {', '.join(retried)}" if retried else "")
          + f"; tasks: {summary['tasks'].line()}")
    return 0


def _deck_point(text):
    """An argparse ``type=``: ``X,Y,Z`` in m, each within the deck-point limit."""
    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"{text!r}: expected three numbers X,Y,Z in m")
    convert = number(-DECK_POINT_LIMIT, DECK_POINT_LIMIT, "m")
    return tuple(convert(part.strip()) for part in parts)


def _atlas(args) -> int:
    scatter = (read_scatter_csv(args.scatter, peak_enhancement=args.peak_enhancement) if args.scatter is not None
               else dataclasses.replace(iacs_north_atlantic(), peak_enhancement=args.peak_enhancement))
    crew = atlas.read_crew(args.crew) if args.crew is not None else None
    points = args.deck_points or [(x, y, 4.0) for x in (-30.0, -15.0, 0.0, 15.0, 30.0) for y in (-4.0, 0.0, 4.0)]
    headings = np.radians(np.arange(args.headings) * 360.0 / args.headings)
    spec = _ship_spec(args)
    with _named_as_options({"criterion": "--criterion", "spreading": "--spreading", "deck_point": "--deck-point",
                            "ship": "--rao"}):
        ship = resolve_ship(spec, progress=True) if spec is not None else SmallShipParticulars()
        outcome = atlas.run_atlas(args.output_dir, crew=crew, deck_points=points, headings=headings,
                                  speeds=args.speeds or [0.0, 5.0, 10.0], scatter=scatter, criterion=args.criterion,
                                  spreading=args.spreading, figures=not args.no_figures, rao=ship)
    print("\n".join(outcome["summary"]))
    print(f"written to {args.output_dir}")
    return 0


def _validate(args) -> int:
    run_all(full=args.full, tables=tuple(args.table) if args.table else TABLES)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
