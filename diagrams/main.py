"""The package's sea-state demonstration: a person on the bundled, sea-trial-like ship motion.

Simulates a human-like person (Winter segments, thesis-like gains) standing at
0, 45 and 90 degrees to the ship's centreline on a 6-minute ship motion, with
both error references of the sensory controller, and writes to OUTPUT_DIR:

- ``com_vs_acceleration_<reference>.png``: CoM angle and acceleration-vector
  angle over time, roll and pitch, per direction (thesis Figure 5.10);
- ``ankle_moments_<reference>.png``: the ship-person moment at the ankle in the
  person's frame (Figure 5.11);
- ``summary.txt``: Pearson correlations between CoM and acceleration angles in
  the person's ship-fixed frame (eqs. 5.15-5.16) and from the inertial vertical
  (Appendix C), falls, largest CoM angles and RMS ankle moments.

`run_demo` is the job; ``shipbalance demo OUTPUT_DIR [--ship-motion FILE.csv |
--hull NAME | --rao FILE | --generic] [--duration S] [sea-state options]`` (alias
``shipbalance-run``, `sysid.cli`) calls it: instead of the bundled motion, a
recorded one, or one generated from a sea state through a parametric hull's
Capytaine RAOs, an RAO file's or the generic ship's (`data_io.ships`).
Everything is written to a temporary folder first and moved into OUTPUT_DIR
only when complete. Bad input (a ship-motion file that cannot be read, an
output folder that cannot be written) is refused before anything is
simulated (`check_output_folder`). Ranges: ``data_io.checks``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from data_io._files import check_output_folder as check_writable_folder
from data_io.errors import ParameterError
from data_io.folders import write_folder
from data_io.sea_state import SeaState, generate_ship_motion
from data_io.ship_motion import ShipMotion, load_sample_ship_motion
from data_io.ships import resolve_ship
from diagrams.parameters import human_like
from diagrams.sea_trial import simulate_trial
from diagrams.systems.controllers import SensoryControllerParameters
from diagrams.visualization import export_trial_html, start_meshcat

DIRECTIONS_DEG = (0.0, 45.0, 90.0)
REFERENCES = ("ship_vertical", "acceleration_vector")


def run_study(ship_motion, *, duration=None, height=1.75, mass=78.0, gain=950.0, directions_deg=DIRECTIONS_DEG,
              references=REFERENCES):
    """Simulate every standing direction (deg) and reference; returns {(reference, direction_deg): TrialResult}."""
    results = {}
    for reference in references:
        gains = SensoryControllerParameters(roll_gain=gain, pitch_gain=gain, error_reference=reference)
        for direction_deg in directions_deg:
            params = human_like(height, mass, direction=np.radians(direction_deg))
            results[reference, direction_deg] = simulate_trial(ship_motion, params, gains, duration=duration)
    return results


def _plots(results, folder: Path):
    matplotlib.use("Agg")

    references = sorted({r for r, _ in results}, key=REFERENCES.index)
    directions_deg = sorted({d for _, d in results})
    for reference in references:
        fig, axes = plt.subplots(len(directions_deg), 2, figsize=(12, 2.6 * len(directions_deg)), sharex=True,
                                 squeeze=False)
        for row, direction_deg in enumerate(directions_deg):
            r = results[reference, direction_deg]
            for col, name in enumerate(("roll", "pitch")):
                ax = axes[row, col]
                ax.plot(r.time, np.degrees(r.acceleration_angles[:, col]), lw=0.8, label="ACCEL")
                ax.plot(r.time, np.degrees(r.com_angles[:, col]), lw=0.8, label="4BAR CoM")
                ax.set_ylabel(f"{direction_deg:.0f} deg: {name} (deg)")
                ax.grid(alpha=0.3)
        axes[0, 0].legend(loc="upper right")
        axes[-1, 0].set_xlabel("time (s)")
        axes[-1, 1].set_xlabel("time (s)")
        fig.suptitle(f"CoM angle vs acceleration-vector angle, person frame (error reference: {reference})")
        fig.tight_layout()
        fig.savefig(folder / f"com_vs_acceleration_{reference}.png", dpi=110)
        plt.close(fig)

        fig, axes = plt.subplots(len(directions_deg), 2, figsize=(12, 2.6 * len(directions_deg)), sharex=True,
                                 squeeze=False)
        for row, direction_deg in enumerate(directions_deg):
            r = results[reference, direction_deg]
            M = r.ankle_moment_person_frame
            for col, name in enumerate(("roll", "pitch")):
                ax = axes[row, col]
                ax.plot(r.time, M[:, col], lw=0.8)
                ax.set_ylabel(f"{direction_deg:.0f} deg: M_{name} (N m)")
                ax.grid(alpha=0.3)
        axes[-1, 0].set_xlabel("time (s)")
        axes[-1, 1].set_xlabel("time (s)")
        fig.suptitle(f"Ship-person moment at the ankle, person frame (error reference: {reference})")
        fig.tight_layout()
        fig.savefig(folder / f"ankle_moments_{reference}.png", dpi=110)
        plt.close(fig)


def summary_text(results, source: str) -> str:
    lines = [f"Sea-trial simulation summary (ship motion: {source})",
             "Pearson r between CoM angle and acceleration-vector angle;",
             "  person = ship-fixed person frame 2 (eqs. 5.15-5.16), inertial = from the inertial vertical (App. C).",
             ""]
    header = (f"{'reference':<20} {'dir':>5} {'r_roll':>8} {'r_pitch':>8} {'r_roll_in':>9} {'r_pitch_in':>10} "
              f"{'max|CoM| roll,pitch (deg)':>26} {'RMS M roll,pitch (N m)':>24} {'wall (s)':>8}  fall")
    lines.append(header)
    for (reference, direction_deg), r in results.items():
        person, inertial = r.correlation("person"), r.correlation("inertial")
        max_com = np.degrees(np.abs(r.com_angles).max(axis=0))
        M = r.ankle_moment_person_frame
        rms = np.sqrt(np.mean((M[:, :2] - M[:, :2].mean(axis=0)) ** 2, axis=0))
        fall = "none" if r.fall is None else f"{r.fall.reason} at {r.fall.time:.2f} s"
        lines.append(f"{reference:<20} {direction_deg:>5.0f} {person['roll']:>8.3f} {person['pitch']:>8.3f} "
                     f"{inertial['roll']:>9.3f} {inertial['pitch']:>10.3f} "
                     f"{max_com[0]:>12.2f},{max_com[1]:>7.2f}      {rms[0]:>10.1f},{rms[1]:>8.1f}    "
                     f"{r.wall_time:>8.2f}  {fall}")
    return "\n".join(lines) + "\n"


_OUTPUT_NAMES = tuple(f"{kind}_{reference}.png" for kind in ("com_vs_acceleration", "ankle_moments")
                      for reference in REFERENCES) + ("summary.txt", "meshcat_trial.html")


def check_output_folder(folder: Path) -> None:
    """Refuse, before anything is simulated, an output folder the demonstration cannot write
    (`data_io._files.check_output_folder` with the demonstration's own file names).

    Raises:
        ParameterError: naming the folder and what is wrong.
    """
    check_writable_folder(folder, files=_OUTPUT_NAMES)


GENERATED_DURATION = 360.0  # s, a generated motion's length when no duration is asked for
GENERATED_SAMPLE_RATE = 50.0  # Hz, of a generated motion


def generated_motion(ship, *, sea_state, heading: float, speed: float, deck_point=(0.0, 0.0, 0.0), seed: int = 0,
                     duration: float = GENERATED_DURATION, spreading=None) -> tuple[ShipMotion, str]:
    """A ship motion from a sea state through ``ship`` (a ship specification, `data_io.ships`) and its
    description; a recorded motion (``motion:FILE``) is read and moved to the deck point instead."""
    model = resolve_ship(ship, progress=True)
    if isinstance(model, ShipMotion):
        point = np.asarray(deck_point, float)
        return (model.at_point(point) if np.any(point != 0) else model), f"{ship}, recorded"
    motion = generate_ship_motion(sea_state, model, duration, GENERATED_SAMPLE_RATE, speed=speed, heading=heading,
                                  seed=seed, deck_point=np.asarray(deck_point, float), spreading=spreading)
    crest = ("long-crested" if spreading is None else
             f"short-crested (cos-2s, s = {spreading.spreading_exponent:g})")
    return motion, (f"{ship} in Hs {sea_state.significant_wave_height:g} m, Tp {sea_state.peak_period:g} s, "
                    f"{crest}, heading {np.degrees(heading):g} deg, {speed:g} m/s, deck point "
                    f"{tuple(float(v) for v in deck_point)} m, seed {seed}")


def run_demo(output_dir, *, ship_motion=None, duration=None, height: float = 1.75, mass: float = 78.0,
             gain: float = 950.0, meshcat: bool = False, ship: str | None = None, sea_state: SeaState | None = None,
             heading: float = np.pi / 2, speed: float = 0.0, deck_point=(0.0, 0.0, 0.0), seed: int = 0,
             spreading=None) -> None:
    """The demonstration (module docstring): every direction and reference simulated, written to `output_dir`.

    output_dir: the folder for the plots and ``summary.txt`` (created; the files are moved in only when
    all are written).  ship_motion: a ship-motion CSV (`data_io.ship_motion` format), None for the
    bundled sample.  duration: s simulated, None for all of the motion.  height (m), mass (kg), gain
    (N m/rad, roll and pitch): the person of `run_study`.  meshcat: also show one trial in Meshcat and
    write it to ``output_dir/meshcat_trial.html``.  Prints the summary.  ship: a ship specification
    (`data_io.ships`: ``generic``, ``hull:NAME``, ``rao:FILE``, ``motion:FILE``) to generate the motion from
    ``sea_state`` (default Hs 2 m, Tp 8 s) at ``heading`` (rad), ``speed`` (m/s), ``deck_point`` (m, ship
    frame) with ``seed`` and, for a short-crested sea, ``spreading`` (`DirectionalSpreading`), for
    ``duration`` s (default 360); not with ``ship_motion``.

    Raises:
        ParameterError: an output folder that cannot be written (``OUTPUT_DIR``), a ship motion of one
            sample (``ship_motion``) or a duration longer than the motion (``duration``), before anything
            is simulated.
    """
    output_dir = Path(output_dir)
    check_output_folder(output_dir)
    if ship is not None and ship_motion is not None:
        raise ParameterError("a ship motion and a ship to generate one: give one", name="ship",
                             expected="ship_motion or ship, not both")
    if ship is not None:
        sea = sea_state if sea_state is not None else SeaState(significant_wave_height=2.0, peak_period=8.0)
        motion, source = generated_motion(ship, sea_state=sea, heading=heading, speed=speed, deck_point=deck_point,
                                          seed=seed, duration=duration or GENERATED_DURATION, spreading=spreading)
    elif ship_motion is None:
        motion, source = load_sample_ship_motion(), ("bundled sample data_io/data/sample_ship_motion.csv, "
                                                      "generated from a sea state, sea-trial-like")
    else:
        motion, source = ShipMotion.load_csv(ship_motion), str(ship_motion)
    span = float(motion.time[-1] - motion.time[0])
    if span <= 0:
        raise ParameterError("the ship motion has a single sample", name="ship_motion",
                             expected="a ship motion that lasts > 0 s")
    if duration is not None and duration > span + 1e-9:
        raise ParameterError(f"{duration:g} s is longer than the ship motion ({span:g} s)", name="duration",
                             expected=f"at most {span:g} s")
    results = run_study(motion, duration=duration, height=height, mass=mass, gain=gain)
    check_output_folder(output_dir)  # unchanged while the trials ran
    text = summary_text(results, source)

    def build(folder: Path) -> None:
        _plots(results, folder)
        (folder / "summary.txt").write_text(text, encoding="utf-8")

    write_folder(output_dir, build, mode="merge", signature="shipbalance demo")
    sys.stdout.write(text)
    sys.stdout.write(f"wrote {output_dir}/summary.txt and plots\n")
    if meshcat:
        page = export_trial_html(results[REFERENCES[-1], DIRECTIONS_DEG[0]], output_dir / "meshcat_trial.html",
                                 meshcat=start_meshcat())
        sys.stdout.write(f"wrote {page} (opens in a browser without Python)\n")
        if sys.stdin.isatty():
            input("Meshcat is serving the trial's animation; press Enter to quit ")
