"""Winter's anthropometric table: segment lengths, mass fractions and radii of gyration of a human body.

One table for the whole package, read without Drake or the model:
``diagrams.parameters.human_like`` builds the four-link model from it, the
synthetic subjects of :mod:`data_io.synthetic.subjects` draw their bodies
about it, and the studies (``diagrams.studies``) take a person's size from it.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["WINTER", "AnthropometricTable"]


@dataclass(frozen=True)
class AnthropometricTable:
    """Segment lengths and inertial fractions for a human-like model.

    Heights of joint centres as fractions of stature H are those of Drillis &
    Contini, reproduced in D. A. Winter, *Biomechanics and Motor Control of
    Human Movement*, 4th ed. (2009), Fig. 4.1.  Mass fractions and CoM
    proximal distances are the thesis' Table 3.2 (from the same source, its
    ref. [51]); radii of gyration about the CoM (fraction of segment length)
    are Winter's Table 4.1.  Link grouping is Table 5.1.
    """

    ankle_height: float = 0.039  # H
    knee_height: float = 0.285  # H
    hip_height: float = 0.530  # H, greater trochanter
    shoulder_height: float = 0.818  # H, glenohumeral joint; the model's neck joint
    ear_canal_height: float = 0.936  # H, where Winter puts the head-and-neck CoM
    hip_width: float = 0.191  # H; hip-joint centres taken half of it apart
    shoulder_width: float = 0.259  # H; arms hang at its ends
    upper_arm_length: float = 0.186  # H
    forearm_length: float = 0.146  # H, elbow to wrist
    trunk_half_width: float = 0.08  # H, lateral semi-axis of an elliptic-cylinder trunk (assumed)
    trunk_half_depth: float = 0.06  # H, fore-aft semi-axis (assumed)
    # mass fractions (Table 3.2)
    foot_mass: float = 0.0145
    shank_mass: float = 0.0465
    thigh_mass: float = 0.100
    trunk_mass: float = 0.497
    upper_arm_mass: float = 0.028
    forearm_hand_mass: float = 0.022
    head_mass: float = 0.081
    # CoM from the proximal joint, fraction of segment length (Table 3.2)
    shank_com: float = 0.433
    thigh_com: float = 0.433
    trunk_com: float = 0.500
    upper_arm_com: float = 0.436
    forearm_hand_com: float = 0.682
    # radius of gyration about the CoM, fraction of segment length (Winter Table 4.1)
    shank_gyration: float = 0.302
    thigh_gyration: float = 0.323
    upper_arm_gyration: float = 0.322
    forearm_hand_gyration: float = 0.468
    head_gyration: float = 0.495  # of the C7 to ear-canal length


WINTER = AnthropometricTable()
