"""Where on a ship, in which sea, a person can stand and work (motion-induced interruptions).

For each case (a deck position, a sea state, the ship's speed and heading
relative to the waves, and the person's standing direction) the ship motion
at that deck point is generated from the ship's response operators
(`data_io.sea_state.generate_ship_motion`), the person is simulated with a
balance controller (`diagrams.sea_trial.simulate_trial`), and the
centre of force (CoF) implied by the ankle reaction is compared with the
base of support (BoS).

CoF at the sole (`sole_centre_of_force`).  The plants give the ship's
force F on the person and its moment M about the ankle point O.  The deck
pushes on the soles, ``h_a`` (the ankle height) below O, so for a reaction
acting at the CoF ``(x, y, -h_a)`` from O, in the person's frame P,
``M = (x, y, -h_a) x F + m_z e_z`` (m_z a free moment about the deck
normal), and::

    x_CoF = -(M_y + h_a F_x) / F_z        y_CoF = (M_x - h_a F_y) / F_z

The shear term ``h_a F`` is what `centre_of_force` (the CoF in the plane
through the ankle joint, ``-M_y / F_z``, ``M_x / F_z``) leaves out: in beam
seas of Hs = 3 m its RMS is about a tenth of the RMS roll moment, and it
moves the CoF outwards (F_y and M_x are anticorrelated), so leaving it out
undercounts MIIs (benchmarks/RESULTS.md, operability).  When the CoF
would have to lie outside the BoS the feet cannot supply the moment: the
person must step or hold on, a motion-induced interruption (MII) in the
sense of Graham's tipping criterion, here with the full dynamics of the
four-link model instead of a rigid body.

The BoS is a rectangle about the ankle (`BaseOfSupportRectangle`): toe and
heel distances from Winter's foot length (0.152 H), a lateral half-width
for a comfortable stance, the ankle 0.039 H above the sole; or a trial's
measured BoS (`BaseOfSupportPolygon.from_measured`, section 3.5 of
"Prediction of Human Postural Response in Shipboard Environments using
Multibody Dynamics and Sensory-based Control").
Each exit is an `MiiEvent` (start, the instant and direction of the
largest margin, the margin in m; `diagrams.studies.mii_criteria.detect_events`).

Both criteria on the same motion (`judge_trial`).  Beside the model's
events, Graham's rigid-body criteria (`diagrams.studies.mii_criteria`) are
evaluated on the same ship motion: the time-domain tipping and sliding
events and Rice's spectral rate.  `criteria_comparison` separates why the
two disagree: the body (four-link model or rigid block) and the limits
(the stance BoS or Graham's empirical tipping coefficients, 0.25 and 0.17
of h, about 0.25 m and 0.17 m either way, wider and more symmetric than
the foot).

A case is *operable* when the person does not fall and the MII rate stays
at or below ``mii_limit_per_minute`` (1 per minute by default, NATO STANAG
4154's criterion, `diagrams.studies.mii_criteria.MII_CRITERION_PER_MINUTE`);
Graham's verdict uses his rate against the same level.  `operability_polar`
assesses headings x deck points for one sea state in one batch
(`diagrams.sea_trial.simulate_batch`, both cores) and `plot_operability_polar`
draws it, falls marked; `OperabilityPolar.table` gives the numbers.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import matplotlib.pyplot as plt
import numpy as np

from data_io.errors import ParameterError
from data_io.sea_state import SeaState, SmallShipParticulars, generate_ship_motion, ship_motion_harmonics
from data_io.ship_motion import ShipMotion
from data_io.ships import resolve_ship
from diagrams.parameters import human_like
from diagrams.sea_trial import TrialSpec, simulate_batch, simulate_trial
# the model's base of support and centre of force at the sole live with the MII criteria they serve;
# they are named here too, where the operability study has always offered them
from diagrams.studies.mii_criteria import (  # noqa: F401 - BaseOfSupportPolygon, centre_of_force re-exported
    MII_CRITERION_PER_MINUTE, BaseOfSupportPolygon, BaseOfSupportRectangle, GrahamCriteria, centre_of_force,
    detect_events, force_estimators, graham_events, match_events, reaction_force_person_frame, rectangle_margin,
    sole_centre_of_force, spectral_mii_rate)
from diagrams.systems.controllers import SensoryControllerParameters


@dataclass(frozen=True)
class OperabilityCase:
    """One situation to assess."""

    deck_point: tuple = (0.0, 0.0, 0.0)  # m, ship frame, from the RAO reference point
    significant_wave_height: float = 2.0  # m
    peak_period: float = 8.0  # s
    peak_enhancement: float = 3.3  # JONSWAP gamma
    heading: float = np.pi / 2  # rad, waves relative to the ship (0 following, pi head seas)
    speed: float = 0.0  # m/s
    direction: float = 0.0  # rad, the person's standing direction (pi/2 faces port)


@dataclass(frozen=True)
class OperabilityOutcome:
    case: OperabilityCase
    fell: bool
    fall_time: float  # s (nan if no fall)
    mii_count: int
    mii_per_minute: float
    max_com_angle: float  # rad, CoM angle from the ship vertical
    cof: np.ndarray = field(repr=False)  # (N, 2) CoF at the sole from the ankle, frame 2, m
    time: np.ndarray = field(repr=False)  # (N,) s
    operable: bool = True
    events: tuple = field(default=(), repr=False)  # the model's MiiEvents (criterion "model")
    graham_events: tuple = field(default=(), repr=False)  # Graham's tipping and sliding MiiEvents, by time
    graham_mii_per_minute: float = float("nan")  # Graham's time-domain rate, tipping + sliding, 1/min
    graham_spectral_mii_per_minute: float = float("nan")  # Rice's rate of the same criteria, 1/min
    graham_operable: bool = True  # Graham's rate at or below the limit (the spectral one when known)
    graham: object = field(default=None, repr=False)  # mii_criteria.ForceEstimators over the whole motion


def count_interruptions(time, inside, *, min_separation: float = 1.0) -> int:
    """Number of times the CoF leaves the BoS, exits closer than `min_separation` s merged."""
    t = np.asarray(time)
    outside = ~np.asarray(inside, bool)
    starts = np.flatnonzero(outside & ~np.r_[False, outside[:-1]])
    count, last = 0, -np.inf
    for i in starts:
        if t[i] - last >= min_separation:
            count += 1
        last = t[i]
    return count


#: The default balance controller: the sensory controller with the acceleration-vector error
#: reference, which keeps the CoM along the apparent vertical.  The published ship-vertical
#: reference leans the person downhill (see diagrams.systems.controllers) and needs several times the
#: ankle moment, so it overstates MIIs (about 11 per minute at Hs = 1 m in beam seas on the
#: generic small ship, against none with this reference).
DEFAULT_CONTROLLER = SensoryControllerParameters(error_reference="acceleration_vector")


def case_motion(case: OperabilityCase, *, duration: float, sample_rate: float, seed: int = 0, rao=None,
                harmonics: bool = True):
    """The ship motion at the case's deck point and its harmonics: ``(ShipMotion, HarmonicMotion)``.

    The motion is ``data_io.sea_state.generate_ship_motion``'s realisation
    with the case's arguments, the harmonics ``ship_motion_harmonics``' of
    the same (None when ``harmonics`` is False: the motion alone, as the
    sweep runs a case). ``rao``: the generic small ship when None; a
    ``ResponseAmplitudeOperator`` for the case's speed and heading; an
    ``RAOSet`` over speeds and headings (a hull's, ``data_io.hull_rao``, or a
    file's, ``data_io.rao_files``); or a recorded ``ShipMotion``, moved to the
    deck point (the sea state, heading and speed do not apply; its harmonics
    are None, so Graham's rate is counted in time, not by Rice's formula); or a ship specification
    string (``data_io.ships``: ``"hull:small-ship"``, ``"rao:FILE"``, ``"motion:FILE"``), resolved.
    """
    if isinstance(rao, str):
        rao = resolve_ship(rao)
    if not (duration > 0 and sample_rate > 0):
        raise ParameterError(f"duration ({duration!r} s) and sample_rate ({sample_rate!r} Hz) must be positive",
                             name="duration" if not duration > 0 else "sample_rate", expected="a positive number")
    if isinstance(rao, ShipMotion):
        return recorded_motion_at(rao, case.deck_point, duration), None
    sea = SeaState(case.significant_wave_height, case.peak_period, case.peak_enhancement)
    ship = rao if rao is not None else SmallShipParticulars()
    options = dict(speed=case.speed, heading=case.heading, seed=seed, deck_point=np.asarray(case.deck_point, float))
    motion = generate_ship_motion(sea, ship, duration, sample_rate, **options)
    return motion, (ship_motion_harmonics(sea, ship, **options) if harmonics else None)


def recorded_motion_at(motion: ShipMotion, deck_point, duration: float) -> ShipMotion:
    """A recorded ship motion moved to ``deck_point`` (m, ship frame, from the recording's point), checked
    to last ``duration`` s (a `ParameterError` naming ``duration`` if it is shorter)."""
    span = float(motion.time[-1] - motion.time[0])
    if duration > span + 1e-9:
        raise ParameterError(f"the recorded ship motion lasts {span:g} s, not {duration:g} s",
                             name="duration", expected=f"at most {span:g} s")
    point = np.asarray(deck_point, float)
    return motion.at_point(point) if np.any(point != 0) else motion


@dataclass(frozen=True)
class ModelJudgement:
    """The four-link model's side of a trial's verdict (`judge_model`): its CoF at the sole against the BoS."""

    cof: np.ndarray = field(repr=False)  # (N, 2) m, CoF at the sole from below the ankle, frame 2
    events: tuple  # the model's MiiEvents (criterion "model"), by time
    mii_per_minute: float  # 1/min, events per simulated minute (first logged sample to the last)
    max_com_angle: float  # rad, largest CoM angle from the ship vertical

    @property
    def mii_count(self) -> int:
        return len(self.events)


def judge_model(result, *, support=BaseOfSupportRectangle(), min_separation: float = 1.0) -> ModelJudgement:
    """The model's CoF at the sole (`sole_centre_of_force`, the support's ankle height) of a `TrialResult`, its
    exits from ``support`` as MII events (`detect_events`: exits closer than ``min_separation`` s merged, the
    count of `count_interruptions`), their rate and the largest CoM tilt: what `judge_trial` and the sweep's
    `diagrams.studies.sweep.simulate_case` both report for the model."""
    cof = sole_centre_of_force(result.ankle_moment_person_frame, reaction_force_person_frame(result),
                               ankle_height=support.ankle_height)
    margin, side = support.margin(cof)
    events = detect_events(result.time, margin, side, criterion="model", min_separation=min_separation)
    minutes = max(result.time[-1] - result.time[0], 1e-9) / 60.0
    p = result.com_position
    tilt = np.arccos(np.clip(p[:, 2] / np.linalg.norm(p, axis=1), -1, 1))
    return ModelJudgement(cof=cof, events=tuple(events), mii_per_minute=len(events) / minutes,
                          max_com_angle=float(tilt.max()))


def judge_trial(result, case: OperabilityCase, *, support=BaseOfSupportRectangle(), criteria=None, motion=None,
                harmonic=None, mii_limit_per_minute: float = MII_CRITERION_PER_MINUTE,
                min_separation: float = 1.0) -> OperabilityOutcome:
    """Judge a simulated trial by the model's CoF and by Graham's criteria (module docstring).

    result: the `TrialResult` of the case.  support: a `BaseOfSupportRectangle`
    or `BaseOfSupportPolygon` (its ankle height places the sole).  criteria: a
    `diagrams.studies.mii_criteria.GrahamCriteria` (default: Graham's for the
    result's person on this support's ankle height).  motion: the whole ship
    motion at the standing point (Graham's rigid body does not fall, so its
    rate counts the whole record; default: the trial's own, up to any fall).
    harmonic: the motion's `HarmonicMotion`, for Rice's spectral rate
    (nan without it); Graham's verdict uses the spectral rate when known.
    """
    direction = result.params.direction
    model = judge_model(result, support=support, min_separation=min_separation)
    rate = model.mii_per_minute
    if criteria is None:
        criteria = GrahamCriteria.for_person(result.params, ankle_height=support.ankle_height)
    if motion is not None:
        estimators = force_estimators(motion, criteria, direction=direction)
    else:
        estimators = force_estimators(result.ship_motion, criteria, direction=direction, time=result.time,
                                      translational_input=result.translational_input)
    graham = graham_events(estimators, min_separation=min_separation)
    graham_list = tuple(sorted(graham["tipping"] + graham["sliding"], key=lambda e: e.time))
    graham_rate = len(graham_list) / (max(estimators.time[-1] - estimators.time[0], 1e-9) / 60.0)
    spectral = spectral_mii_rate(harmonic, criteria, direction=direction).total if harmonic is not None else np.nan
    judged = spectral if np.isfinite(spectral) else graham_rate
    return OperabilityOutcome(case=case, fell=result.fell, fall_time=result.fall.time if result.fell else np.nan,
                              mii_count=model.mii_count, mii_per_minute=rate, max_com_angle=model.max_com_angle,
                              cof=model.cof, time=result.time,
                              operable=(not result.fell) and rate <= mii_limit_per_minute,
                              events=model.events, graham_events=graham_list, graham_mii_per_minute=graham_rate,
                              graham_spectral_mii_per_minute=float(spectral),
                              graham_operable=bool(judged <= mii_limit_per_minute), graham=estimators)


def assess_case(case: OperabilityCase, *, duration: float = 300.0, seed: int = 0, params=None,
                controller=DEFAULT_CONTROLLER, rao=None, support=BaseOfSupportRectangle(),
                mii_limit_per_minute: float = MII_CRITERION_PER_MINUTE, sample_rate: float = 50.0,
                criteria=None) -> OperabilityOutcome:
    """Simulate one case and judge it (see the module docstring and `judge_trial`)."""
    motion, harmonic = case_motion(case, duration=duration, sample_rate=sample_rate, seed=seed, rao=rao)
    person = (params if params is not None else human_like()).with_direction(case.direction)
    result = simulate_trial(motion, person, controller, duration=duration, output_rate=sample_rate)
    return judge_trial(result, case, support=support, criteria=criteria, motion=motion, harmonic=harmonic,
                       mii_limit_per_minute=mii_limit_per_minute)


def assess_cases(cases, *, duration: float = 300.0, seed: int = 0, params=None, controller=DEFAULT_CONTROLLER,
                 rao=None, support=BaseOfSupportRectangle(), mii_limit_per_minute: float = MII_CRITERION_PER_MINUTE,
                 sample_rate: float = 50.0, criteria=None, threads: int | None = None) -> list[OperabilityOutcome]:
    """`assess_case` for many cases at once: one `diagrams.sea_trial.simulate_batch` on every core.

    Each outcome equals `assess_case`'s for the same case and options (the
    batch integrates each trial as the compiled engine does, bitwise).
    """
    cases = list(cases)
    person = params if params is not None else human_like()
    motions = [case_motion(case, duration=duration, sample_rate=sample_rate, seed=seed, rao=rao) for case in cases]
    specs = [TrialSpec(ship_motion=motion, params=person.with_direction(case.direction), controller=controller,
                       duration=duration, output_rate=sample_rate) for case, (motion, _) in zip(cases, motions)]
    results = simulate_batch(specs, threads=threads)
    return [judge_trial(result, case, support=support, criteria=criteria, motion=motion, harmonic=harmonic,
                        mii_limit_per_minute=mii_limit_per_minute)
            for case, result, (motion, harmonic) in zip(cases, results, motions)]


def operability_map(deck_points, wave_heights, *, base_case: OperabilityCase = OperabilityCase(), **options):
    """Assess every deck point for every significant wave height; returns a (points, heights) array of
    outcomes.  Other case fields come from `base_case`; options go to `assess_case`."""
    out = np.empty((len(deck_points), len(wave_heights)), dtype=object)
    for i, point in enumerate(deck_points):
        for j, hs in enumerate(wave_heights):
            case = dataclasses.replace(base_case, deck_point=tuple(point), significant_wave_height=float(hs))
            out[i, j] = assess_case(case, **options)
    return out


def plot_operability(outcomes, deck_labels, wave_heights, ax=None):
    """MIIs per minute as a map over deck points and wave heights; falls marked with x."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4))
    rates = np.array([[o.mii_per_minute for o in row] for row in outcomes])
    image = ax.imshow(rates, origin="lower", aspect="auto", cmap="magma_r")
    ax.set_xticks(range(len(wave_heights)), [f"{h:g}" for h in wave_heights])
    ax.set_yticks(range(len(deck_labels)), deck_labels)
    ax.set_xlabel("significant wave height Hs (m)")
    for i, row in enumerate(outcomes):
        for j, o in enumerate(row):
            ax.text(j, i, "x" if o.fell else f"{o.mii_per_minute:.1f}", ha="center", va="center",
                    color="tab:blue" if o.operable else "tab:red")
    plt.colorbar(image, ax=ax, label="MIIs per minute")
    return ax


# ---------------------------------------------------------------------------
# Operability over headings and deck points, both criteria
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class OperabilityPolar:
    """Outcomes of one sea state over headings x deck points (`operability_polar`).

    headings: (H,) rad (0 following seas, pi head seas); deck_points: D
    points (ship frame, m); outcomes: (H, D) `OperabilityOutcome`;
    mii_limit_per_minute: the criterion level both verdicts use.
    """

    headings: np.ndarray
    deck_points: tuple
    outcomes: np.ndarray = field(repr=False)
    mii_limit_per_minute: float = MII_CRITERION_PER_MINUTE

    def rates(self, criterion: str = "model") -> np.ndarray:
        """(H, D) MIIs per minute: ``"model"``, ``"graham"`` (time domain) or ``"graham_spectral"`` (Rice)."""
        attribute = {"model": "mii_per_minute", "graham": "graham_mii_per_minute",
                     "graham_spectral": "graham_spectral_mii_per_minute"}
        if criterion not in attribute:
            raise ParameterError(f"criterion must be one of {tuple(attribute)}, got {criterion!r}", name="criterion",
                                 expected=" or ".join(map(repr, attribute)))
        return np.array([[getattr(o, attribute[criterion]) for o in row] for row in self.outcomes], float)

    @property
    def fell(self) -> np.ndarray:
        """(H, D) bool: the model fell."""
        return np.array([[o.fell for o in row] for row in self.outcomes], bool)

    def table(self, labels=None) -> str:
        """One line per heading and deck point: both criteria's rates and verdicts, falls."""
        labels = labels if labels is not None else [f"({x:g}, {y:g}, {z:g})" for x, y, z in self.deck_points]
        width = max(len("deck point"), *(len(label) for label in labels))
        lines = [f"{'heading':>7}  {'deck point':<{width}}  {'model /min':>10}  {'Graham /min':>11}  "
                 f"{'Rice /min':>9}  {'model':>8}  {'Graham':>8}",
                 f"{'deg':>7}  {'':<{width}}  {'':>10}  {'(time)':>11}  {'(spectral)':>9}  "
                 f"{f'<= {self.mii_limit_per_minute:g}':>8}  {f'<= {self.mii_limit_per_minute:g}':>8}"]
        for i, heading in enumerate(self.headings):
            for j, label in enumerate(labels):
                o = self.outcomes[i, j]
                verdict = "FELL" if o.fell else ("ok" if o.operable else "not ok")
                lines.append(f"{np.degrees(heading):7.0f}  {label:<{width}}  {o.mii_per_minute:10.2f}  "
                             f"{o.graham_mii_per_minute:11.2f}  {o.graham_spectral_mii_per_minute:9.2f}  "
                             f"{verdict:>8}  {'ok' if o.graham_operable else 'not ok':>8}")
        return "\n".join(lines)


def operability_polar(headings, deck_points, *, base_case: OperabilityCase = OperabilityCase(),
                      **options) -> OperabilityPolar:
    """Assess every heading (rad) at every deck point for the sea state of `base_case`, in one batch.

    Other case fields come from `base_case`; options go to `assess_cases`
    (``mii_limit_per_minute`` also sets the polar's criterion level).
    """
    headings = np.asarray(headings, float).ravel()
    points = tuple(tuple(float(v) for v in point) for point in deck_points)
    cases = [dataclasses.replace(base_case, heading=float(h), deck_point=point) for h in headings for point in points]
    outcomes = np.empty((headings.size, len(points)), dtype=object)
    for k, outcome in enumerate(assess_cases(cases, **options)):
        outcomes[divmod(k, len(points))] = outcome
    return OperabilityPolar(headings=headings, deck_points=points, outcomes=outcomes,
                            mii_limit_per_minute=options.get("mii_limit_per_minute", MII_CRITERION_PER_MINUTE))


def plot_operability_polar(polar: OperabilityPolar, labels=None, *, axes=None):
    """MIIs per minute against heading, one line per deck point: the model (left) and Graham (right).

    The plot's angle is where the waves come from, the bow up and port to
    the left (a heading beta of the waves' travel relative to the ship puts
    them at ``pi - beta``); tick labels give beta in degrees.  The criterion
    level is the dashed circle; the model's falls are marked x; Graham's
    spectral (Rice) rate is dotted beside his time-domain count.
    """
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(11, 5.2), subplot_kw={"projection": "polar"})
    labels = labels if labels is not None else [f"({x:g}, {y:g}, {z:g}) m" for x, y, z in polar.deck_points]
    order = np.argsort(np.mod(np.pi - polar.headings, 2 * np.pi))
    theta = np.mod(np.pi - polar.headings, 2 * np.pi)[order]
    closed = np.r_[theta, theta[:1] + 2 * np.pi]
    model, graham, rice = (polar.rates(c)[order] for c in ("model", "graham", "graham_spectral"))
    fell = polar.fell[order]
    top = max(np.nanmax(np.r_[model.ravel(), graham.ravel(), rice.ravel(), 0.0]), 1.5 * polar.mii_limit_per_minute)
    for ax, title in zip(axes, ("four-link model: CoF at the sole vs BoS", "Graham's rigid body: tipping + sliding")):
        ax.set_theta_zero_location("N")
        ax.set_theta_direction(1)
        ax.plot(np.linspace(0, 2 * np.pi, 181), np.full(181, polar.mii_limit_per_minute), "--", color="tab:red",
                lw=1.0, label=f"criterion {polar.mii_limit_per_minute:g} MII/min")
        ax.set_ylim(0, top * 1.05)
        ax.set_rlabel_position(202.5)  # towards following seas, where rates are low
        ticks = np.radians(np.arange(0, 360, 45))
        ax.set_xticks(ticks, [f"{np.degrees(np.mod(np.pi - t, 2 * np.pi)):.0f}" for t in ticks])
        ax.set_title(title, fontsize="medium", pad=14)
    axes[0].figure.text(0.5, -0.1, "MIIs per minute against heading (deg): 180 head seas at the top, 90 waves "
                        "from port on the left, 0 following seas", ha="center", fontsize="small")
    for j, label in enumerate(labels):
        color = f"C{j}"
        axes[0].plot(closed, np.r_[model[:, j], model[:1, j]], "-o", ms=3, color=color, label=label)
        if fell[:, j].any():
            axes[0].plot(theta[fell[:, j]], model[fell[:, j], j], "x", ms=9, mew=2, color="black")
        axes[1].plot(closed, np.r_[graham[:, j], graham[:1, j]], "-o", ms=3, color=color, label=label)
        axes[1].plot(closed, np.r_[rice[:, j], rice[:1, j]], ":", color=color)
    if fell.any():
        axes[0].plot([], [], "x", color="black", mew=2, label="fell")
    axes[0].legend(loc="lower left", bbox_to_anchor=(-0.15, -0.25), fontsize="small")
    axes[1].plot([], [], ":", color="0.3", label="Rice (spectral)")
    axes[1].legend(loc="lower right", bbox_to_anchor=(1.15, -0.25), fontsize="small")
    return axes


@dataclass(frozen=True)
class CriteriaComparison:
    """The model's MIIs against Graham's on the same motion, and why they differ (`criteria_comparison`).

    counts: MII events for each body ("four-link": the model's CoF at the
    sole; "rigid": Graham's rigid body's) against each set of limits
    ("stance": the person's BoS; "graham": Graham's tipping coefficients),
    over the same ``minutes``.  agreement: the model's events (predicted)
    against Graham's tipping events (observed) within ``window`` s:
    `diagrams.studies.mii_criteria.EventMatch` (hits are events both
    count; misses Graham's alone; false alarms the model's alone).
    rms_cof: (x, y) RMS of each body's CoF, m.
    """

    counts: dict
    agreement: object
    minutes: float
    rms_cof: dict

    def table(self) -> str:
        """The 2 x 2 counts per minute, the event agreement and the RMS CoF, as text."""
        rate = {key: n / self.minutes for key, n in self.counts.items()}
        a = self.agreement
        return "\n".join([
            f"MIIs per minute over {self.minutes:.1f} min   limits: stance BoS   Graham l/h",
            f"  four-link model CoF             {rate['four-link', 'stance']:9.2f}   "
            f"{rate['four-link', 'graham']:10.2f}",
            f"  Graham's rigid body CoF         {rate['rigid', 'stance']:9.2f}   {rate['rigid', 'graham']:10.2f}",
            f"events of both (within {a.window[0]:+g}..{a.window[1]:+g} s): {len(a.hits)}, "
            f"model only: {len(a.false_alarms)}, Graham only: {len(a.misses)}",
            "RMS CoF (x, y), m: four-link ({:.3f}, {:.3f}), rigid ({:.3f}, {:.3f})".format(
                *self.rms_cof["four-link"], *self.rms_cof["rigid"]),
        ])


def criteria_comparison(outcome: OperabilityOutcome, *, support=BaseOfSupportRectangle(), window=(-1.0, 1.0),
                        min_separation: float = 1.0) -> CriteriaComparison:
    """Separate the body from the limits in the model-against-Graham disagreement of one outcome.

    Both bodies' CoFs (the four-link model's at the sole from the ankle;
    Graham's rigid body's from the point below its CoM, which for the
    upright person is the ankle) are tested against both limits (``support``,
    the stance; Graham's ``+-(l/h) h``), over the samples both have (up to a
    fall).  Where the rows differ the body does (the model's own motion: it
    leans into the apparent vertical and its links accelerate); where the
    columns differ the limits do.
    """
    graham = outcome.graham
    n = min(outcome.time.size, graham.time.size)
    time = outcome.time[:n]
    c = graham.criteria
    bodies = {"four-link": outcome.cof[:n], "rigid": graham.rigid_centre_of_force[:n]}
    limits = {"stance": support.margin,
              "graham": lambda p: rectangle_margin(p, forward=c.stance_half_length, backward=c.stance_half_length,
                                                   half_width=c.stance_half_width)}
    counts, events = {}, {}
    for body, points in bodies.items():
        for name, margin_of in limits.items():
            margin, side = margin_of(points)
            events[body, name] = detect_events(time, margin, side, criterion=f"{body}/{name}",
                                               min_separation=min_separation)
            counts[body, name] = len(events[body, name])
    agreement = match_events([e.start for e in events["four-link", "stance"]],
                             [e.start for e in events["rigid", "graham"]], window=window)
    rms = {body: tuple(float(v) for v in np.sqrt(np.mean(points**2, axis=0))) for body, points in bodies.items()}
    return CriteriaComparison(counts=counts, agreement=agreement, minutes=max(time[-1] - time[0], 1e-9) / 60.0,
                              rms_cof=rms)
