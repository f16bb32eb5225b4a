"""Stability of the closed loop along a simulated trial (thesis section 5.7).

Two linearizations of plant + controller, with the ship-motion input held at
its value at each operating point:

- `linearize_closed_loop`: Drake's ``FirstOrderTaylorApproximation`` of the
  closed-loop diagram (either plant), exact (AutoDiffXd).
- `thesis_linearization`: eqs. 5.28-5.34: the mass matrix A at the point,
  K and C by forward differences of the active forces f (gravity and control
  moments) in the angles and in the speeds, and the companion matrix
  ``[[0, I], [A^-1 K, A^-1 C]]``.

At an upright equilibrium on a still, level ship the two agree (every term
the thesis drops vanishes there).  Along a moving trajectory they differ,
because eq. 5.34 drops three terms of the exact Jacobian of
``[qdot; vdot] = [T(q) v; A(q)^-1 (f + b)]``:

- ``mass_matrix``: the state dependence of A times the accelerations,
  ``-A^-1 (dA/dq_i) vdot``;
- ``bryant_rate``: that of the Bryant-rate map, ``d(T v)/dq`` and ``T - I``;
- ``bias``: the velocity and ship-acceleration terms b outside f,
  ``A^-1 db/dx``.

`linearization_terms` computes each exactly: `ClosedLoopEquations` reads A, f
and b from the closed-loop diagram's `KanePlant` (`CalcMassMatrix`,
`CalcActiveForces`, `CalcBiasForces`) in AutoDiffXd (the plant and controller
kernels are differentiated by complex step inside); their sum with the
thesis' part equals Drake's linearization, which the tests check.

`stability_along_trial` linearizes every ``interval`` seconds (0.5 s, the
thesis' choice), tracks eigenvalues from point to point by minimum-distance
assignment (not by sort order), pairs complex conjugates explicitly, and
offers the Table 5.4 summary, the stability margin (largest real part) over
time, the least-damped mode's joint participation, and a Figure 5.13 plot.
`stability_series` and `analysis_from_series` keep an analysis in a study's
``trials/<key>.npz`` and read it back; `table_5_4` sets its Table 5.4 beside
the thesis' printed one.
"""

from __future__ import annotations

from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.systems.controllers import LinearQuadraticRegulator
from pydrake.systems.framework import InputPortSelection, OutputPortSelection
from pydrake.systems.primitives import (ConstantVectorSource, ControllabilityMatrix, FirstOrderTaylorApproximation,
                                        LinearSystem)
from scipy.optimize import linear_sum_assignment

from data_io.checks import TIME_LIMIT, check_count, check_parameter
from data_io.errors import ParameterError
from diagrams.parameters import PendulumParameters
from diagrams.sea_trial import MakeSeaTrialDiagram
from diagrams.studies.thesis_values import TABLE_5_4, TABLE_5_4_COLUMNS
from diagrams.systems.controllers import LinearStateFeedbackController


def MakeClosedLoopDiagram(params: PendulumParameters, controller, *, plant: str = "kane",
                          ship_motion=np.zeros(12)):
    """`MakeSeaTrialDiagram` driven by a constant ship-motion vector (the value of its
    ``ship_motion`` ConstantVectorSource, settable per context)."""
    source = ConstantVectorSource(np.asarray(ship_motion, float))
    diagram = MakeSeaTrialDiagram(params, source, controller, plant=plant)
    diagram.set_name("closed_loop")
    return diagram


class ClosedLoopLinearizer:
    """Linearizes one closed-loop diagram at many operating points (state, ship vector)."""

    def __init__(self, params: PendulumParameters, controller, *, plant: str = "kane"):
        self.params = params
        self.diagram = MakeClosedLoopDiagram(params, controller, plant=plant)
        self.context = self.diagram.CreateDefaultContext()
        self._source = self.diagram.GetSubsystemByName("ship_motion")
        self._plant = self.diagram.GetSubsystemByName("plant")

    def __call__(self, state, ship_motion_vector) -> np.ndarray:
        """The closed loop's state matrix (2n x 2n) at this state and ship-motion value."""
        src_ctx = self._source.GetMyMutableContextFromRoot(self.context)
        self._source.get_mutable_source_value(src_ctx).SetFromVector(np.asarray(ship_motion_vector, float))
        self._plant.GetMyMutableContextFromRoot(self.context).SetContinuousState(np.asarray(state, float))
        lin = FirstOrderTaylorApproximation(self.diagram, self.context,
                                            input_port_index=InputPortSelection.kNoInput,
                                            output_port_index=OutputPortSelection.kNoOutput)
        return np.array(lin.A())


def linearize_closed_loop(params, controller, state, ship_motion_vector, *, plant: str = "kane") -> np.ndarray:
    """Drake's linearization of plant + controller at one operating point."""
    return ClosedLoopLinearizer(params, controller, plant=plant)(state, ship_motion_vector)


class ClosedLoopEquations:
    """The pieces of the closed loop's equations, A4 vdot = f + b (eq. 4.50), at operating points.

    Reads them from the `KanePlant` of a closed-loop diagram
    (`KanePlant.CalcMassMatrix`, `CalcActiveForces`, `CalcBiasForces`, its
    time derivatives), with the controller's moments in f: in float for the
    thesis' finite differences, and in AutoDiffXd (derivatives in every state
    component, exact: the plant and controller kernels are differentiated by
    complex step) for the exact split.
    """

    def __init__(self, params: PendulumParameters, controller):
        self.params = params
        self.n = params.num_free
        self._float = self._Parts(MakeClosedLoopDiagram(params, controller))
        self._autodiff = self._Parts(self._float.diagram.ToAutoDiffXd())

    class _Parts:
        def __init__(self, diagram):
            self.diagram = diagram
            self.context = diagram.CreateDefaultContext()
            self.plant = diagram.GetSubsystemByName("plant")
            self.source = diagram.GetSubsystemByName("ship_motion")
            self.plant_context = self.plant.GetMyMutableContextFromRoot(self.context)
            self.source_context = self.source.GetMyMutableContextFromRoot(self.context)

    def _float_at(self, state, ship_motion_vector):
        parts = self._float
        parts.source.get_mutable_source_value(parts.source_context).SetFromVector(np.asarray(ship_motion_vector, float))
        parts.plant_context.SetContinuousState(np.asarray(state, float))
        return parts

    def mass_matrix(self, state, ship_motion_vector) -> np.ndarray:
        parts = self._float_at(state, ship_motion_vector)
        return np.array(parts.plant.CalcMassMatrix(parts.plant_context), float)

    def active_forces(self, state, ship_motion_vector) -> np.ndarray:
        parts = self._float_at(state, ship_motion_vector)
        return np.array(parts.plant.CalcActiveForces(parts.plant_context), float)

    def derivatives(self, state, ship_motion_vector) -> dict[str, np.ndarray]:
        """Values and exact state Jacobians of qdot, vdot, A4, f and b at one point.

        Keys: ``vdot`` (n), ``A`` (n, n); ``d_qdot``, ``d_vdot``, ``d_f``,
        ``d_b`` (n, 2n); ``d_A`` (2n, n, n), the derivative of A4 in each state.
        """
        parts = self._autodiff
        n = self.n
        ship = np.array([AutoDiffXd(float(v)) for v in np.asarray(ship_motion_vector, float)], dtype=object)
        parts.source.get_mutable_source_value(parts.source_context).SetFromVector(ship)
        parts.plant_context.SetContinuousState(InitializeAutoDiff(np.asarray(state, float)).reshape(-1))
        xdot = parts.plant.EvalTimeDerivatives(parts.plant_context).CopyToVector()
        A = parts.plant.CalcMassMatrix(parts.plant_context)
        f = parts.plant.CalcActiveForces(parts.plant_context)
        b = parts.plant.CalcBiasForces(parts.plant_context)

        def jacobian(values):
            return np.asarray(ExtractGradient(np.asarray(values).reshape(-1)), float).reshape(-1, 2 * n)

        dA = jacobian(A).reshape(n, n, 2 * n).transpose(2, 0, 1)
        dx = jacobian(xdot)
        return {"vdot": np.asarray(ExtractValue(xdot[n:]), float).reshape(-1),
                "A": np.asarray(ExtractValue(A), float).reshape(n, n),
                "d_qdot": dx[:n], "d_vdot": dx[n:], "d_A": dA, "d_f": jacobian(f), "d_b": jacobian(b)}


def thesis_linearization(params: PendulumParameters, controller, state, ship_motion_vector, *, epsilon: float = 1e-7,
                         difference: str = "forward", equations: ClosedLoopEquations | None = None) -> np.ndarray:
    """Eqs. 5.28-5.34: companion matrix from A(x_p) and finite differences of f.

    ``difference="forward"`` is the thesis' (x_i + epsilon); ``"central"``
    halves the truncation error's order.  equations: a `ClosedLoopEquations`
    to reuse across points.
    """
    if difference not in ("forward", "central"):
        raise ParameterError(f"difference must be 'forward' or 'central', got {difference!r}", name="difference")
    eq = equations or ClosedLoopEquations(params, controller)
    n = params.num_free
    x = np.asarray(state, float)
    A = eq.mass_matrix(x, ship_motion_vector)
    f_p = eq.active_forces(x, ship_motion_vector)
    D = np.empty((n, 2 * n))
    for i in range(2 * n):
        e = np.zeros(2 * n)
        e[i] = epsilon
        f_plus = eq.active_forces(x + e, ship_motion_vector)
        if difference == "forward":
            D[:, i] = (f_plus - f_p) / epsilon
        else:
            D[:, i] = (f_plus - eq.active_forces(x - e, ship_motion_vector)) / (2 * epsilon)
    K, C = D[:, :n], D[:, n:]  # eqs. 5.31-5.33
    Ainv = np.linalg.inv(A)
    return np.block([[np.zeros((n, n)), np.eye(n)], [Ainv @ K, Ainv @ C]])  # eq. 5.34


def linearization_terms(params: PendulumParameters, controller, state, ship_motion_vector, *,
                        equations: ClosedLoopEquations | None = None) -> dict[str, np.ndarray]:
    """The exact Jacobian of the closed loop split into the thesis' part and the three
    terms eq. 5.34 drops (see the module docstring); each (2n x 2n), exact (AutoDiffXd).

    Keys: ``thesis`` (eq. 5.34 with exact derivatives of f), ``mass_matrix``,
    ``bryant_rate``, ``bias``, ``full`` (their sum) and ``direct`` (the
    Jacobian of the time derivatives themselves).
    """
    eq = equations or ClosedLoopEquations(params, controller)
    n = params.num_free
    d = eq.derivatives(state, ship_motion_vector)
    Ainv = np.linalg.inv(d["A"])
    Z, I = np.zeros((n, n)), np.eye(n)
    df, db = d["d_f"], d["d_b"]
    thesis = np.block([[Z, I], [Ainv @ df[:, :n], Ainv @ df[:, n:]]])
    mass = np.zeros((2 * n, 2 * n))
    for i in range(n):
        mass[n:, i] = -Ainv @ (d["d_A"][i] @ d["vdot"])
    bryant = np.block([[d["d_qdot"][:, :n], d["d_qdot"][:, n:] - I], [Z, Z]])
    bias = np.block([[Z, Z], [Ainv @ db[:, :n], Ainv @ db[:, n:]]])
    full = thesis + mass + bryant + bias
    return {"thesis": thesis, "mass_matrix": mass, "bryant_rate": bryant, "bias": bias, "full": full,
            "direct": np.vstack((d["d_qdot"], d["d_vdot"]))}


# --------------------------------------------------------------------------
# eigenvalues along a trial
# --------------------------------------------------------------------------

def track_eigenvalues(eigenvalues: np.ndarray) -> np.ndarray:
    """Reorder each row so that column j follows one eigenvalue branch in time.

    Each branch's next value is predicted by linear extrapolation of its last
    two, and the new eigenvalues are assigned to the predictions by the
    assignment that minimises the total distance (scipy's
    linear_sum_assignment), so branches that cross, and changes of sort order,
    do not swap branches.
    """
    ev = np.asarray(eigenvalues, complex)
    tracked = np.empty_like(ev)
    order = np.argsort(ev[0].real + 1e-9 * ev[0].imag)
    tracked[0] = ev[0][order]
    for k in range(1, ev.shape[0]):
        predicted = tracked[k - 1] if k == 1 else 2 * tracked[k - 1] - tracked[k - 2]
        cost = np.abs(predicted[:, None] - ev[k][None, :])
        rows, cols = linear_sum_assignment(cost)
        tracked[k, rows] = ev[k, cols]
    return tracked


def conjugate_partners(tracked: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
    """For each branch, the branch holding its complex conjugate most of the time (itself if real)."""
    K, m = tracked.shape
    partners = np.arange(m)
    for j in range(m):
        if np.median(np.abs(tracked[:, j].imag)) <= tolerance:
            continue
        votes = np.zeros(m)
        for k in range(K):
            d = np.abs(tracked[k] - np.conj(tracked[k, j]))
            d[j] = np.inf
            votes[np.argmin(d)] += 1
        partners[j] = int(np.argmax(votes))
    return partners


@dataclass(frozen=True)
class StabilityAnalysis:
    """Closed-loop linearizations along a trial."""

    time: np.ndarray  # (K,) s, operating points
    state_matrices: np.ndarray  # (K, 2n, 2n)
    eigenvalues: np.ndarray  # (K, 2n) tracked branches
    partners: np.ndarray  # (2n,) conjugate branch of each branch
    com_angle: np.ndarray  # (K,) rad, CoM angle from the ship vertical
    state_names: tuple

    @property
    def margin(self) -> np.ndarray:
        """Largest real part at each point (1/s): negative means stable."""
        return self.eigenvalues.real.max(axis=1)

    @property
    def stable_throughout(self) -> bool:
        return bool(np.all(self.margin < 0))

    def summary(self) -> list[dict]:
        """Table 5.4: mean, RMS, min and max of the real and imaginary parts per branch.

        Imaginary parts keep the branch's sign; ``pair`` names the conjugate
        branch (itself for real eigenvalues).
        """
        rows = []
        for j in range(self.eigenvalues.shape[1]):
            lam = self.eigenvalues[:, j]
            re, im = lam.real, lam.imag
            rows.append(dict(branch=j, pair=int(self.partners[j]), mean_re=re.mean(), mean_im=im.mean(),
                             rms_re=np.sqrt(np.mean(re**2)), rms_im=np.sign(im.mean() or 1.0) * np.sqrt(np.mean(im**2)),
                             min_re=re.min(), min_im=im.min(), max_re=re.max(), max_im=im.max()))
        return sorted(rows, key=lambda r: r["mean_re"])

    def summary_text(self) -> str:
        lines = [f"{'branch':>6} {'pair':>4} {'mean Re':>9} {'mean Im':>9} {'RMS Re':>9} {'RMS Im':>9} "
                 f"{'min Re':>9} {'min Im':>9} {'max Re':>9} {'max Im':>9}"]
        for r in self.summary():
            lines.append(f"{r['branch']:>6} {r['pair']:>4} " + " ".join(
                f"{r[k]:>9.3g}" for k in ("mean_re", "mean_im", "rms_re", "rms_im", "min_re", "min_im",
                                          "max_re", "max_im")))
        return "\n".join(lines)

    def least_damped_mode(self, index: int | None = None) -> dict:
        """The mode with the largest real part at point `index` (default: where the margin is
        largest) and how much each joint angle takes part (normalised eigenvector magnitudes)."""
        k = int(np.argmax(self.margin)) if index is None else index
        w, V = np.linalg.eig(self.state_matrices[k])
        j = int(np.argmax(w.real))
        n = len(self.state_names) // 2
        mag = np.abs(V[:n, j])
        mag = mag / mag.max()
        return {"time": float(self.time[k]), "eigenvalue": complex(w[j]),
                "participation": dict(zip(self.state_names[:n], mag))}

    def plot(self, ax_eigen=None, ax_angle=None, branches=None):
        """Figure 5.13: CoM angle (top) and eigenvalue real parts (bottom) over time."""
        if ax_eigen is None:
            fig, (ax_angle, ax_eigen) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
        if ax_angle is not None:
            ax_angle.plot(self.time, np.degrees(self.com_angle))
            ax_angle.set_ylabel("CoM angle from ship vertical (deg)")
            ax_angle.grid(alpha=0.3)
        idx = range(self.eigenvalues.shape[1]) if branches is None else branches
        for j in idx:
            ax_eigen.plot(self.time, self.eigenvalues[:, j].real, lw=0.8)
        ax_eigen.axhline(0.0, color="k", lw=0.8)
        ax_eigen.set_xlabel("time (s)")
        ax_eigen.set_ylabel("Re(lambda) (1/s)")
        ax_eigen.grid(alpha=0.3)
        return ax_eigen


def stability_series(analysis: StabilityAnalysis | None, prefix: str = "stability_") -> dict:
    """The arrays of a stability analysis that a study's ``trials/<key>.npz`` keeps for Table 5.4 and Figure
    5.13 (flat float names for ``np.savez``; none for None): ``stability_time`` (K,) s,
    ``stability_eigen_real`` and ``stability_eigen_imag`` (K, 2n) 1/s, the tracked branches,
    ``stability_partners`` (2n,), ``stability_com_angle`` (K,) rad from the ship's vertical."""
    if analysis is None:
        return {}
    return {f"{prefix}time": np.asarray(analysis.time, float),
            f"{prefix}eigen_real": np.asarray(analysis.eigenvalues.real, float),
            f"{prefix}eigen_imag": np.asarray(analysis.eigenvalues.imag, float),
            f"{prefix}partners": np.asarray(analysis.partners, float),
            f"{prefix}com_angle": np.asarray(analysis.com_angle, float)}


def analysis_from_series(series, prefix: str = "stability_") -> StabilityAnalysis | None:
    """The :class:`StabilityAnalysis` of :func:`stability_series`' arrays (without the state matrices and state
    names, which the file does not keep); None when the arrays are absent or their shapes disagree."""
    names = tuple(f"{prefix}{n}" for n in ("time", "eigen_real", "eigen_imag", "partners", "com_angle"))
    if not all(n in series for n in names):
        return None
    t, re, im, partners, angle = (np.asarray(series[n], float) for n in names)
    if re.ndim != 2 or re.shape != im.shape or re.shape[0] != t.size or angle.shape != t.shape or \
            partners.shape != (re.shape[1],):
        return None
    return StabilityAnalysis(time=t, state_matrices=np.zeros((t.size, 0, 0)), eigenvalues=re + 1j * im,
                             partners=partners.astype(int), com_angle=angle, state_names=())


def table_5_4(analysis: StabilityAnalysis) -> list[dict]:
    """Table 5.4 of one trial, with the thesis' printed table beside: the rows of
    :meth:`StabilityAnalysis.summary` (1/s; ``rms_im`` signed by the branch's mean imaginary part, as the
    thesis' second column) sorted by mean real part, and beside the k-th the thesis' row of the same rank by
    mean real part (``thesis_*``; :data:`diagrams.studies.thesis_values.TABLE_5_4`, a 0 deg case of another
    person: a comparison of spectra, not of branches). ``stable`` is whether the branch's real part stayed
    negative at every operating point (the thesis: all did)."""
    thesis = sorted(TABLE_5_4, key=lambda r: r[0])
    out = []
    for k, row in enumerate(analysis.summary()):
        entry = {"rank": k, "branch": row["branch"], "pair": row["pair"],
                 **{c: float(row[c]) for c in TABLE_5_4_COLUMNS}, "stable": bool(row["max_re"] < 0.0)}
        if k < len(thesis):
            entry.update({f"thesis_{c}": float(v) for c, v in zip(TABLE_5_4_COLUMNS, thesis[k])})
        out.append(entry)
    return out


#: most operating points one trial is linearized at, checked before the grid is made: a 1-hour trial every
#: 0.05 s is 72,000 (each point a 28 x 28 state matrix, 6 kB, and a Drake linearization, milliseconds);
#: ``interval=1e-12`` would ask for terabytes
MAX_OPERATING_POINTS = 100_000


def _operating_points(times, interval):
    """Indices of the samples nearest below each multiple of `interval` from the start.

    Raises:
        ParameterError: ``interval`` is not a finite number of seconds > 0, or asks for more than
            :data:`MAX_OPERATING_POINTS` points along ``times``.
    """
    interval = check_parameter(interval, "interval", 0.0, TIME_LIMIT, "s", low_open=True)
    check_count((times[-1] - times[0]) / interval + 1, "interval", MAX_OPERATING_POINTS, what="operating points",
                limit_name="diagrams.studies.stability.MAX_OPERATING_POINTS")
    picks = np.unique(np.searchsorted(times, np.arange(times[0], times[-1] + 1e-9, interval) - 1e-9))
    return picks[picks < times.size]


def stability_along_trial(result, controller, *, interval: float = 0.5, plant: str = "kane",
                          linearizer: ClosedLoopLinearizer | None = None) -> StabilityAnalysis:
    """Linearize the closed loop of a `TrialResult` every `interval` seconds."""
    params = result.params
    times = result.time
    picks = _operating_points(times, interval)
    lin = linearizer or ClosedLoopLinearizer(params, controller, plant=plant)
    states = np.concatenate((result.positions, result.velocities), axis=1)
    mats = np.array([lin(states[k], result.ship_motion[k]) for k in picks])
    ev = np.linalg.eigvals(mats)
    tracked = track_eigenvalues(ev)
    p = result.com_position[picks]
    com_angle = np.arccos(np.clip(p[:, 2] / np.linalg.norm(p, axis=1), -1, 1))
    names = tuple(result.position_names) + tuple(result.velocity_names)
    return StabilityAnalysis(time=times[picks], state_matrices=mats, eigenvalues=tracked,
                             partners=conjugate_partners(tracked), com_angle=com_angle, state_names=names)


def compare_with_thesis_method(result, controller, *, interval: float = 0.5) -> dict:
    """Along a trial: how far eq. 5.34 is from the exact linearization, and which dropped
    term accounts for it.

    Returns per-point arrays: ``thesis_vs_exact`` (largest eigenvalue
    difference relative to the largest eigenvalue magnitude, thesis' finite
    differences vs exact), and for each dropped term the same figure when only
    that term is added to the thesis' matrix (``with_<term>``), plus the norm of
    each term (``norm_<term>``).
    """
    params = result.params
    times = result.time
    picks = _operating_points(times, interval)
    states = np.concatenate((result.positions, result.velocities), axis=1)
    out = {"time": times[picks], "thesis_vs_exact": []}
    for term in ("mass_matrix", "bryant_rate", "bias"):
        out[f"with_{term}"] = []
        out[f"norm_{term}"] = []

    def eig_distance(M, exact_eigs):
        e = np.linalg.eigvals(M)
        rows, cols = linear_sum_assignment(np.abs(e[:, None] - exact_eigs[None, :]))
        return np.max(np.abs(e[rows] - exact_eigs[cols])) / np.max(np.abs(exact_eigs))

    equations = ClosedLoopEquations(params, controller)
    for k in picks:
        terms = linearization_terms(params, controller, states[k], result.ship_motion[k], equations=equations)
        exact = np.linalg.eigvals(terms["full"])
        out["thesis_vs_exact"].append(eig_distance(thesis_linearization(params, controller, states[k],
                                                                         result.ship_motion[k], equations=equations),
                                                    exact))
        for term in ("mass_matrix", "bryant_rate", "bias"):
            out[f"with_{term}"].append(eig_distance(terms["thesis"] + terms[term], exact))
            out[f"norm_{term}"].append(np.linalg.norm(terms[term]))
    return {k: np.asarray(v) for k, v in out.items()}


# --------------------------------------------------------------------------
# controller design with Drake's tools
# --------------------------------------------------------------------------

def free_moment_slots(params: PendulumParameters) -> np.ndarray:
    """Indices (into the 12 joint-moment inputs) of the axes of the free DOF."""
    return np.flatnonzero(np.asarray(params.free))


def open_loop_linearization(params: PendulumParameters, *, plant: str = "kane", state=None,
                            ship_motion=np.zeros(12)):
    """(A, B) of the plant alone at a state, inputs the moments about the free axes."""
    diagram = MakeSeaTrialDiagram(params, ConstantVectorSource(np.asarray(ship_motion, float)), None, plant=plant)
    ctx = diagram.CreateDefaultContext()
    n = params.num_free
    x = np.zeros(2 * n) if state is None else np.asarray(state, float)
    diagram.GetSubsystemByName("plant").GetMyMutableContextFromRoot(ctx).SetContinuousState(x)
    control = diagram.GetInputPort("control_moments")
    control.FixValue(ctx, np.zeros(12))
    lin = FirstOrderTaylorApproximation(diagram, ctx, input_port_index=control.get_index(),
                                        output_port_index=OutputPortSelection.kNoOutput)
    return np.array(lin.A()), np.array(lin.B())[:, free_moment_slots(params)]


@dataclass(frozen=True)
class LqrDesign:
    """An LQR balance controller for the upright person on a still, level deck."""

    controller: object  # LinearStateFeedbackController
    gain: np.ndarray  # (12, 2n)
    controllability_rank: int
    closed_loop_eigenvalues: np.ndarray


def design_lqr(params: PendulumParameters, *, angle_scale: float = 0.05, rate_scale: float = 0.5,
               moment_scale: float = 200.0, plant: str = "kane") -> LqrDesign:
    """Drake's LinearQuadraticRegulator on the open-loop plant, Bryson's rule weights.

    Q = diag(1/angle_scale^2 (rad), 1/rate_scale^2 (rad/s)), R = 1/moment_scale^2 (N m)
    per free axis.  Checks controllability with Drake's ControllabilityMatrix.
    """
    A, B = open_loop_linearization(params, plant=plant)
    n = params.num_free
    rank = int(np.linalg.matrix_rank(ControllabilityMatrix(LinearSystem(A, B, np.zeros((0, 2 * n)),
                                                                        np.zeros((0, B.shape[1]))))))
    Q = np.diag(np.r_[np.full(n, angle_scale**-2), np.full(n, rate_scale**-2)])
    R = np.eye(B.shape[1]) / moment_scale**2
    K, _ = LinearQuadraticRegulator(A, B, Q, R)
    gain = np.zeros((12, 2 * n))
    gain[free_moment_slots(params)] = K
    return LqrDesign(controller=LinearStateFeedbackController(params, gain), gain=gain,
                     controllability_rank=rank, closed_loop_eigenvalues=np.linalg.eigvals(A - B @ K))
