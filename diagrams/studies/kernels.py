"""Compile the numba kernels once, in the process that starts a pool, before the pool starts.

Every compiled kernel of the package is ``numba.njit(cache=True)``: its machine code is written
beside its module (``__pycache__/*.nbi``, ``*.nbc``) the first time it is compiled and loaded from
there afterwards. On a fresh clone nothing is there yet, and a pool's workers, started together,
would each compile the same kernels at the same time: the same minute of compilation once per
worker, which on a two-core machine with other work running is what made the first run take
minutes. `compile_kernels` makes this process compile (or load) them first, by running each kind
of call a study's tasks make on a tiny input; the workers then load the machine code from the
cache. Numba keys the cache on each kernel's source file and signature, so the calls below use
the same argument types as the real tasks (float64 arrays, the sensory controller, the Kane
plant's float and complex-step paths).

`compile_kernels` returns which parts it compiled; calling it again in the same process costs
nothing (numba's dispatchers are already compiled).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from data_io.errors import ParameterError
from data_io.instruments.tekscan import InsoleRecording, read_tekscan_ascii, write_tekscan_ascii
from data_io.sea_state import HarmonicMotion
from data_io.ship_motion import SHIP_TRANSLATIONAL
from diagrams.parameters import human_like
from diagrams.sea_trial import simulate_trial
from diagrams.studies.stability import ClosedLoopLinearizer
from diagrams.systems.controllers import SensoryController, SensoryControllerParameters
from diagrams.systems.kane_plant import KaneModel

#: The parts `compile_kernels` knows: the recordings' readers, the closed-loop trial (compiled
#: engine and its post-processing, the controller's and plant's batch evaluations that
#: identification uses), and the stability study's linearizations (AutoDiffXd through the
#: complex-step kernels).
PARTS = ("processing", "simulation", "stability")

_compiled: set[str] = set()


def compile_kernels(parts=PARTS) -> tuple[str, ...]:
    """Compile (or load from numba's cache) the kernels of ``parts`` in this process.

    Returns the parts compiled by this call (those compiled before in this process are skipped).

    Raises:
        ParameterError: a part that is not in `PARTS`.
    """
    unknown = [p for p in parts if p not in PARTS]
    if unknown:
        raise ParameterError(f"unknown kernel parts {unknown}", name="parts", expected=f"some of {PARTS}")
    done = []
    for part in PARTS:
        if part not in parts or part in _compiled:
            continue
        if part == "processing":
            _tiny_insole_file()
        if part == "simulation":
            _tiny_trial()
        if part == "stability":  # the closed loop linearized once: the AutoDiffXd path, not the simulation's
            params = human_like()
            ship = np.zeros(12)
            ship[SHIP_TRANSLATIONAL] = (0.1, 0.0, 0.2)
            ClosedLoopLinearizer(params, SensoryControllerParameters())(np.full(2 * params.num_free, 0.01), ship)
        _compiled.add(part)
        done.append(part)
    return tuple(done)


def _tiny_insole_file():
    """A two-frame Tekscan file written by the package's writer and read back (the reader's parser)."""
    recording = InsoleRecording(values=np.ones((2, 3, 2)), valid=np.ones((3, 2), bool), frame_numbers=np.arange(1, 3),
                                seconds_per_frame=0.01, row_spacing=0.01, col_spacing=0.01, sensel_area=1e-4)
    with tempfile.TemporaryDirectory(prefix="shipbalance-kernels-") as folder:
        path = Path(folder) / "tiny.asf"
        write_tekscan_ascii(path, recording)
        read_tekscan_ascii(path)


def _tiny_trial() -> None:
    """A 0.2-s trial on the compiled engine, and the batch evaluations identification makes."""
    params = human_like()
    motion = HarmonicMotion.per_dof(roll=([0.05], [0.6], [0.0]), heave=([0.3], [0.6], [0.0]))
    ship = motion.evaluate(np.arange(41) * 0.05)
    result = simulate_trial(ship, params, SensoryControllerParameters(), duration=0.2, engine="compiled")
    states = np.concatenate((result.positions, result.velocities), axis=1)
    SensoryController(params).evaluate_batch(states, result.ship_motion)
    model = KaneModel(params, "acceleration")
    model.evaluate_batch(states, result.ship_motion, np.zeros((len(states), 12)))
    model.evaluate_batch(states, result.ship_motion, np.zeros((len(states), 12)), vdot=result.accelerations)
