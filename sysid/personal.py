"""A subject's four-link model from their recordings (thesis sections 3.3.3, 3.4.2 and 5.1).

Which numbers come from where:

- mass: the subject's whole-body mass from the load cell and the ship's
  motion (eq. 3.32, :func:`data_io.analysis.subject_mass.robust_mass`), given
  by the caller;
- link masses: that mass times the Table 3.2 mass fractions of each link's
  segments (Table 5.1's grouping, :attr:`data_io.analysis.body_com.CentersOfMass.link_mass_fractions`);
- geometry: from the motion capture, in the person frame P with its origin at
  the midpoint ``A`` of the two ankle joints: the joints J1 = A, J2 = the
  knees' midpoint, J3 = the hip joint, J4 = the neck joint, the top of the
  head, and each link's CoM (eq. 3.12 recombined per link). The subject's
  mean posture over all trials is taken as the model's zero posture (every
  link frame parallel to P), so ``joint_to_joint`` and ``com`` of link k are
  the medians over frames of ``J_{k+1} - J_k`` and ``G_k - J_k`` in P (a
  real stance has the knee a few centimetres ahead of the ankle: link 1's
  ``joint_to_joint`` keeps that forward part instead of forcing it onto Z);
- inertias: the package's human-like body (:func:`diagrams.parameters.human_like`,
  Winter's radii of gyration) for the measured stature and mass, each link's
  principal moments scaled by its mass ratio and squared length ratio to
  that body's (a segment table gives radii of gyration as fractions of the
  segment's length).

The model's ankle is then at A; the synthetic subjects of the bundled sample
pivot about a point 2-5 cm in front of A (their ``ankle_set_back``), which
moves the ankle moment by the normal force times that offset, a near
constant that the gain identification absorbs in its per-trial intercepts
(:mod:`sysid.identification`).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from data_io.analysis.body_com import BODY_SEGMENTS, IPI_JOINT_MAP, JointNameMap
from data_io.analysis.subject_mass import (
    MassSummary,
    inertia_ratios_from_inertia,
    robust_mass,
    spatial_mass_estimate,
    whole_body_inertia,
)
from data_io.errors import DataFormatError, ParameterError
from data_io.frames import GRAVITY, person_rotation
from data_io.trial_processing import ProcessedTrial
from diagrams.parameters import CONTROLLED, LinkParameters, PendulumParameters, human_like

__all__ = ["ankle_midpoint", "link_mass_fractions", "personal_parameters", "subject_mass"]

_LINK_NAMES = ("shank", "thigh", "trunk", "head")


def link_mass_fractions() -> np.ndarray:
    """(4,) Table 3.2's mass fractions summed per link (Table 5.1)."""
    return np.array([sum(s.mass_fraction for s in BODY_SEGMENTS if s.link == k) for k in (1, 2, 3, 4)])


def ankle_midpoint(trial: ProcessedTrial, frames: np.ndarray | None = None) -> np.ndarray:
    """(3,) m: the median midpoint of the two ankle joints over ``frames`` (all by default), ship axes."""
    mid = trial.ankles.mean(axis=1)
    return np.median(mid if frames is None else mid[frames], axis=0)


def _chain(trial: ProcessedTrial, joint_map: JointNameMap) -> tuple[np.ndarray, np.ndarray]:
    """(F, 5, 3) joints J1..J4 and the head's top, (F, 4, 3) link CoMs: person frame P from A."""
    j = trial.joints
    name = joint_map.resolve
    head_top = [k for k in j if k.startswith(name("Head")) and k.endswith("_End")]
    if not head_top:
        raise DataFormatError(f"{trial.name}: the skeleton has no End Site above {name('Head')!r} (the top of the "
                              "head)", field="joints", expected=f"an End Site {name('Head')}_End in the BVH hierarchy")
    points = np.stack([trial.ankles.mean(axis=1), 0.5 * (j[name("LShin")] + j[name("RShin")]), j[name("Hip")],
                       j[name("Neck")], j[head_top[0]]], axis=1)
    A = ankle_midpoint(trial)
    R_SP = person_rotation(trial.direction)
    return (points - A) @ R_SP, (trial.link_coms - A) @ R_SP


def personal_parameters(trials: Sequence[ProcessedTrial], mass: float, *, joint_map: JointNameMap = IPI_JOINT_MAP,
                        gravity: float = GRAVITY, direction: float = 0.0,
                        free=CONTROLLED) -> PendulumParameters:
    """The subject's ``PendulumParameters`` from their processed trials and mass (module docstring).

    ``direction`` is the model's standing direction (rad); the geometry does
    not depend on it (it is measured in the person's own frame).
    """
    if not trials:
        raise ParameterError("personal_parameters needs at least one processed trial", name="trials",
                             expected="one or more ProcessedTrials")
    chains, coms = zip(*(_chain(t, joint_map) for t in trials))
    frames = [t.capture_inside() for t in trials]
    joints = np.concatenate([c[f] for c, f in zip(chains, frames)])
    link_coms = np.concatenate([c[f] for c, f in zip(coms, frames)])
    joint_to_joint = np.median(np.diff(joints, axis=1), axis=0)  # (4, 3)
    com = np.median(link_coms - joints[:, :4], axis=0)
    stature = float(np.median(joints[:, 4, 2]) + np.median([t.ankles[f].mean(axis=1)[:, 2].mean() - t.deck_height
                                                             for t, f in zip(trials, frames)]))
    masses = mass * link_mass_fractions() / link_mass_fractions().sum()
    reference = human_like(stature, mass)
    links = []
    for k, ref in enumerate(reference.links):
        scale = masses[k] / ref.mass * (np.linalg.norm(joint_to_joint[k]) / np.linalg.norm(ref.joint_to_joint)) ** 2
        links.append(LinkParameters(_LINK_NAMES[k], float(masses[k]), tuple(com[k]), tuple(joint_to_joint[k]),
                                    tuple(np.array(ref.inertia) * scale)))
    return PendulumParameters(links=tuple(links), gravity=gravity, direction=direction, free=free)


def _inertia_ratios():
    """d, b of eq. 3.23 from the package's human-like body (the processing does not know the subject's)."""
    z, masses, coms, inertias = 0.0, [], [], []
    for link in human_like(1.75, 78.0).links:
        masses.append(link.mass)
        coms.append(np.array(link.com) + [0.0, 0.0, z])
        inertias.append(link.inertia)
        z += link.joint_to_joint[2]
    mass, _, inertia = whole_body_inertia(masses, coms, inertias)
    return inertia_ratios_from_inertia(inertia, mass)


def subject_mass(trials: Sequence[ProcessedTrial]) -> MassSummary:
    """The subject's mass from the load cell and the ship's motion (eq. 3.32), the median over their trials."""
    ratios = _inertia_ratios()
    estimates = []
    for t in trials:
        m = t.mass_samples
        estimates.append(spatial_mass_estimate(m.ship, m.com, m.left_foot, m.right_foot, m.left_force, ratios,
                                               com_velocity=m.com_velocity, com_acceleration=m.com_acceleration))
    return robust_mass(estimates)

