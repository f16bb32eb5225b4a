"""Test-side reference kinematics, written independently of the plant's kernel.

Harmonic ship motion with exact derivatives, Bryant matrices, and the
Bryant-rate relation, so that tests can build ship-motion inputs and check the
plants against them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def bryant(t):
    return rot_x(t[0]) @ rot_y(t[1]) @ rot_z(t[2])


def rate_matrix(t):
    """E(theta): body-fixed angular velocity = E theta_dot for XYZ Bryant angles."""
    c2, s2, c3, s3 = np.cos(t[1]), np.sin(t[1]), np.cos(t[2]), np.sin(t[2])
    return np.array([[c2 * c3, s3, 0], [-c2 * s3, c3, 0], [s2, 0, 1]])


def skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


@dataclass(frozen=True)
class HarmonicShip:
    """Ship angles and deck-point inertial position as sums of sines, exact derivatives."""

    angle_amplitude: tuple = (0.12, 0.05, 0.03)  # rad
    angle_frequency: tuple = (0.9, 1.3, 0.7)  # rad/s
    angle_phase: tuple = (0.3, 1.1, -0.4)
    position_amplitude: tuple = (0.4, 0.6, 1.2)  # m
    position_frequency: tuple = (0.8, 1.1, 0.6)  # rad/s
    position_phase: tuple = (0.0, 0.5, 1.0)
    drift_velocity: tuple = (5.0, 0.0, 0.0)  # m/s, a constant ship velocity

    def _sines(self, amplitude, frequency, phase, t):
        A, w, p = map(np.asarray, (amplitude, frequency, phase))
        s, c = np.sin(w * t + p), np.cos(w * t + p)
        return A * s, A * w * c, -A * w**2 * s

    def angles(self, t):
        return self._sines(self.angle_amplitude, self.angle_frequency, self.angle_phase, t)

    def deck(self, t):
        """Inertial position, velocity, acceleration of the deck point O."""
        p, v, a = self._sines(self.position_amplitude, self.position_frequency, self.position_phase, t)
        d = np.asarray(self.drift_velocity)
        return p + d * t, v + d, a

    def port_vector(self, t):
        """The plant's 12-vector: angles, omega_S, alpha_S, a_O in the ship frame."""
        th, thd, thdd = self.angles(t)
        E = rate_matrix(th)
        # dE/dt by differentiating E along the trajectory (central difference of an
        # analytic matrix function, step 1e-6: error ~1e-12).
        h = 1e-6
        Edot = (rate_matrix(self.angles(t + h)[0]) - rate_matrix(self.angles(t - h)[0])) / (2 * h)
        omega = E @ thd
        alpha = E @ thdd + Edot @ thd
        R = bryant(th)
        _, _, a = self.deck(t)
        return np.concatenate((th, omega, alpha, R.T @ a))
