"""Where on a ship, in which sea, a person can stand and work (motion-induced interruptions).

For each case (a deck position, a sea state, the ship's speed and heading
relative to the waves, and the person's standing direction) the ship motion
at that deck point is generated from the ship's response operators
(`data_io.sea_state.generate_ship_motion`), the person is simulated with a
balance controller (`diagrams.sea_trial.simulate_trial`), and the
centre of force (CoF) implied by the ankle reaction is compared with the
base of support (BoS).

CoF from the ankle reaction.  The ship's moment on the person about the
ankle point O, in the person's frame 2, is ``M = r_CoF x F`` for a reaction
acting in the deck plane at the CoF, so ``x_CoF = -M_y / F_z`` and
``y_CoF = M_x / F_z`` (F_z: the deck-normal reaction).  When the CoF would
have to lie outside the BoS the feet cannot supply the moment: the person
must step or hold on, a motion-induced interruption (MII) in the sense of
Graham's tipping criterion, here with the full dynamics of the four-link
model instead of a rigid body.

The BoS is a rectangle about the ankle (`BaseOfSupportRectangle`): toe and
heel distances from Winter's foot length (0.152 H), and a lateral half-width
for a comfortable stance.  A case is *operable* when the person does not
fall and the MII rate stays at or below ``mii_limit_per_minute`` (1 per
minute by default, the common criterion for working on deck, e.g. NATO
STANAG 4154).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from diagrams.systems.controllers import SensoryControllerParameters
from diagrams.parameters import human_like


@dataclass(frozen=True)
class BaseOfSupportRectangle:
    """The base of support about the ankle point, in the person's frame 2, m."""

    toe: float = 0.152 * 1.75 * 0.75  # forward reach of the toes (Winter foot length, 3/4 ahead of the ankle)
    heel: float = 0.152 * 1.75 * 0.25  # rearward reach of the heels
    half_width: float = 0.15  # lateral half-width of a comfortable stance (outer foot edges)

    def contains(self, x, y) -> np.ndarray:
        x, y = np.asarray(x), np.asarray(y)
        return (x <= self.toe) & (x >= -self.heel) & (np.abs(y) <= self.half_width)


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
    cof: np.ndarray = field(repr=False)  # (N, 2) CoF from the ankle in frame 2, m
    time: np.ndarray = field(repr=False)  # (N,) s
    operable: bool = True


def centre_of_force(ankle_moment_person, vertical_force) -> np.ndarray:
    """(N, 2) CoF (x, y) from the ankle in frame 2: x = -M_y / F_z, y = M_x / F_z."""
    M = np.asarray(ankle_moment_person, float)
    Fz = np.asarray(vertical_force, float)
    if np.any(Fz <= 0):
        bad = int(np.argmax(Fz <= 0))
        raise ValueError(f"sample {bad}: the deck-normal reaction is {Fz[bad]:.3g} N; the feet have left "
                         "the deck and there is no centre of force")
    return np.stack((-M[:, 1] / Fz, M[:, 0] / Fz), axis=1)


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


def assess_case(case: OperabilityCase, *, duration: float = 300.0, seed: int = 0, params=None,
                controller=DEFAULT_CONTROLLER, rao=None, support=BaseOfSupportRectangle(),
                mii_limit_per_minute: float = 1.0, sample_rate: float = 50.0) -> OperabilityOutcome:
    """Simulate one case and judge it (see the module docstring)."""
    from data_io.sea_state import SeaState, SmallShipParticulars, generate_ship_motion
    from diagrams.sea_trial import simulate_trial

    sea = SeaState(case.significant_wave_height, case.peak_period, case.peak_enhancement)
    motion = generate_ship_motion(sea, rao if rao is not None else SmallShipParticulars(), duration, sample_rate,
                                  speed=case.speed, heading=case.heading, seed=seed,
                                  deck_point=np.asarray(case.deck_point, float))
    person = (params if params is not None else human_like()).with_direction(case.direction)
    result = simulate_trial(motion, person, controller, duration=duration, output_rate=sample_rate)
    cof = centre_of_force(result.ankle_moment_person_frame, result.reaction_force[:, 2])
    inside = support.contains(cof[:, 0], cof[:, 1])
    count = count_interruptions(result.time, inside)
    minutes = max(result.time[-1] - result.time[0], 1e-9) / 60.0
    p = result.com_position
    tilt = np.arccos(np.clip(p[:, 2] / np.linalg.norm(p, axis=1), -1, 1))
    rate = count / minutes
    return OperabilityOutcome(case=case, fell=result.fell, fall_time=result.fall.time if result.fell else np.nan,
                              mii_count=count, mii_per_minute=rate, max_com_angle=float(tilt.max()), cof=cof,
                              time=result.time, operable=(not result.fell) and rate <= mii_limit_per_minute)


def operability_map(deck_points, wave_heights, *, base_case: OperabilityCase = OperabilityCase(), **options):
    """Assess every deck point for every significant wave height; returns a (points, heights) array of
    outcomes.  Other case fields come from `base_case`; options go to `assess_case`."""
    import dataclasses
    out = np.empty((len(deck_points), len(wave_heights)), dtype=object)
    for i, point in enumerate(deck_points):
        for j, hs in enumerate(wave_heights):
            case = dataclasses.replace(base_case, deck_point=tuple(point), significant_wave_height=float(hs))
            out[i, j] = assess_case(case, **options)
    return out


def plot_operability(outcomes, deck_labels, wave_heights, ax=None):
    """MIIs per minute as a map over deck points and wave heights; falls marked with x."""
    import matplotlib.pyplot as plt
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
