"""The deck's reaction on a standing person, split between the two feet by statics.

The four-link model (and a rigid standing body) gives one wrench: the force
``F`` of the ship on the person and its moment ``M`` about a point ``P0``
(for the model: its reaction force and ankle moment about O, ship frame S).
A person stands on two feet, so the instruments under the feet (the load cell
under the left foot, the two insoles; thesis sections 3.4.1-3.4.3) each see a
part of it. The split used here, written once for every generator:

1. The overall centre of pressure ``q`` on the deck (the plane
   ``z = deck_height`` of S, normal ``n = +Z``) and the free moment about
   ``n``: ``M = (q - P0) x F + m_n n`` has one solution with ``q`` on the
   deck when ``F . n > 0``::

       q_x - P0_x = -(M_y - (z_d - P0_z) F_x) / F_z
       q_y - P0_y = (M_x + (z_d - P0_z) F_y) / F_z
       m_n = M_z - [(q - P0) x F]_z

   (the centre of force of `data_io.frames.centre_of_force`, on the plane
   ``z_d - P0_z`` above ``P0``).

2. ``q`` is written as ``lambda a_L + (1 - lambda) a_R + delta e``, with
   ``a_L``, ``a_R`` the feet's anchor points on the deck (the ankles'
   projections), ``l`` the unit vector from ``a_R`` to ``a_L`` and
   ``e = l x n`` the person's front: ``lambda = (q - a_R) . l / |a_L - a_R|``
   (the left foot's share of the load) and ``delta = (q - a_R) . e`` (a common
   fore-aft shift of both feet's centres of pressure).
3. Each foot carries its share of the whole force and of the free moment:
   ``f_L = lambda F``, ``f_R = (1 - lambda) F`` at ``c_L = a_L + delta e``,
   ``c_R = a_R + delta e``. Then ``f_L + f_R = F`` and
   ``(c_L - P0) x f_L + (c_R - P0) x f_R + m_n n = M`` exactly.

A share outside 0..1 means a foot would have to pull on the deck (the model's
ankle asks for a centre of pressure outside the stance, where a person would
step); it is kept, so the statics stay exact, and flagged
(:attr:`FootLoads.outside_stance`); :meth:`FootLoads.within_stance` gives
what two feet can carry, for the instruments under them.

Everything is in the ship frame S (X bow, Y port, Z up; the symbol table of
``diagrams.parameters``), SI units; arrays have one row per sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from data_io.errors import ParameterError
from data_io.frames import centre_of_force

__all__ = ["FootLoads", "split_deck_reaction"]


@dataclass(frozen=True)
class FootLoads:
    """The two feet's deck reactions (module docstring), ship frame, one row per sample.

    Attributes:
        left_force, right_force: (N, 3) N, deck on each foot.
        left_centre, right_centre: (N, 3) m, each foot's centre of pressure, on the deck.
        left_free_moment, right_free_moment: (N,) N m, about the deck normal.
        left_share: (N,) lambda, the left foot's share of the load.
        centre: (N, 3) m, the overall centre of pressure q.
        front: (N, 3) the unit vector e (person's front), on the deck.
    """

    left_force: np.ndarray
    right_force: np.ndarray
    left_centre: np.ndarray
    right_centre: np.ndarray
    left_free_moment: np.ndarray
    right_free_moment: np.ndarray
    left_share: np.ndarray
    centre: np.ndarray
    front: np.ndarray

    @property
    def outside_stance(self) -> np.ndarray:
        """(N,) bool: a foot would pull on the deck (share outside 0..1)."""
        return (self.left_share < 0.0) | (self.left_share > 1.0)

    def within_stance(self) -> "FootLoads":
        """What feet can carry: the share limited to 0..1, the rest as it is.

        Where the model asks for a centre of pressure outside the stance (a
        person would step there), one foot carries the whole force at its
        own centre; the statics are then not exact at those samples
        (:attr:`outside_stance` marks them).
        """
        share = np.clip(self.left_share, 0.0, 1.0)
        force = self.left_force + self.right_force
        free = self.left_free_moment + self.right_free_moment
        return FootLoads(left_force=share[:, None] * force, right_force=(1.0 - share)[:, None] * force,
                         left_centre=self.left_centre, right_centre=self.right_centre,
                         left_free_moment=share * free, right_free_moment=(1.0 - share) * free,
                         left_share=share, centre=self.centre, front=self.front)


def split_deck_reaction(
    force: np.ndarray,
    moment: np.ndarray,
    point: np.ndarray,
    left_anchor: np.ndarray,
    right_anchor: np.ndarray,
    *,
    deck_height: float,
) -> FootLoads:
    """Split the wrench (``force``, ``moment`` about ``point``) between two feet (module docstring).

    Args:
        force: (N, 3) N, the deck's force on the person, S.
        moment: (N, 3) N m, its moment about ``point``, S.
        point: (3,) or (N, 3) m, the moment's reference point P0, S.
        left_anchor, right_anchor: (3,) or (N, 3) m, the feet's anchor points
            on the deck (their z is replaced by ``deck_height``).
        deck_height: m, z of the deck in S.

    Raises:
        ParameterError: the normal force is not positive (the deck would not hold
            the person up), naming the first such sample.
    """
    F = np.atleast_2d(np.asarray(force, dtype=float))
    M = np.atleast_2d(np.asarray(moment, dtype=float))
    n = F.shape[0]
    P0 = np.broadcast_to(np.asarray(point, dtype=float), (n, 3))
    a_L = np.array(np.broadcast_to(np.asarray(left_anchor, dtype=float), (n, 3)))
    a_R = np.array(np.broadcast_to(np.asarray(right_anchor, dtype=float), (n, 3)))
    a_L[:, 2] = deck_height
    a_R[:, 2] = deck_height
    if M.shape != F.shape or F.shape[1:] != (3,):
        raise ParameterError(f"force {F.shape} and moment {M.shape} must both be (N, 3)",
                             name="force" if F.shape[1:] != (3,) else "moment", expected="(N, 3) arrays of one length")
    bad = np.flatnonzero(~(F[:, 2] > 0))
    if bad.size:
        raise ParameterError(f"sample {int(bad[0])}: normal force {float(F[bad[0], 2])!r} N is not positive",
                             name=f"force[sample {int(bad[0])}, 'z']",
                             expected="a positive normal force (N) in every sample")
    # step 1: the overall centre of pressure on the deck and the free moment
    h = deck_height - P0[:, 2]
    r = np.empty((n, 3))
    r[:, :2] = centre_of_force(F, M, plane_height=h)
    r[:, 2] = h
    free = M[:, 2] - (r[:, 0] * F[:, 1] - r[:, 1] * F[:, 0])
    q = P0 + r
    # step 2: share and fore-aft shift
    separation = a_L - a_R
    width = np.linalg.norm(separation, axis=1)
    lateral = separation / width[:, None]
    front = np.cross(lateral, np.array([0.0, 0.0, 1.0]))
    rel = q - a_R
    share = np.einsum("ij,ij->i", rel, lateral) / width
    shift = np.einsum("ij,ij->i", rel, front)
    # step 3: each foot's part
    return FootLoads(
        left_force=share[:, None] * F, right_force=(1.0 - share)[:, None] * F,
        left_centre=a_L + shift[:, None] * front, right_centre=a_R + shift[:, None] * front,
        left_free_moment=share * free, right_free_moment=(1.0 - share) * free,
        left_share=share, centre=q, front=front,
    )
