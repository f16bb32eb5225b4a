"""The four-link model of a virtual subject (thesis Table 5.1): its ``PendulumParameters``.

The subject's body, balance and links computed from its skeleton are
:mod:`data_io.synthetic.subjects` (no model there); this module builds the
model the generator simulates from them.
"""

from __future__ import annotations

import numpy as np

from data_io.synthetic.subjects import LINK_NAMES, Body, link_properties
from data_io.frames import GRAVITY
from diagrams.parameters import CONTROLLED, LinkParameters, PendulumParameters

__all__ = ["pendulum_parameters"]


def pendulum_parameters(body: Body, direction: float) -> PendulumParameters:
    """The model's :class:`~diagrams.parameters.PendulumParameters` for ``body`` standing at ``direction`` (rad).

    The controlled pattern of chapter 5 (``CONTROLLED``), the thesis' gravity;
    links from :func:`data_io.synthetic.subjects.link_properties` with the
    products of inertia dropped.
    """
    props = link_properties(body)
    links = tuple(LinkParameters(name, float(props.masses[k]), tuple(props.coms[k]), tuple(props.joint_to_joint[k]),
                                 tuple(np.diag(props.inertias[k])))
                  for k, name in enumerate(LINK_NAMES))
    return PendulumParameters(links=links, gravity=GRAVITY, direction=float(direction), free=CONTROLLED)
