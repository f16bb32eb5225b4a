"""Drake systems of a person standing on a moving ship deck, their wiring, the runner and the studies.

Layout:

- `diagrams.parameters`: parameter dataclasses, locking patterns, factories,
  and the one symbol table of frames and points every module refers to.
- `diagrams.systems`: the Drake systems (`KanePlant`, `MultibodyTwin`,
  `ShipMotionSource`, the controllers) and their compiled kernels.
- `diagrams.sea_trial`: the wiring (`MakeSeaTrialDiagram`) and the runner
  (`simulate_trial`, `TrialResult`).
- `diagrams.studies`: what uses them: stability (section 5.7), the validation
  tables and their independent reference models (section 4.5), operability.
- `diagrams.visualization` (Meshcat) and `diagrams.opensim_export` (.osim,
  .mot): seeing and exporting a trial.
- `diagrams.main`: the sea-state demonstration (``shipbalance demo``).

The names a script needs are importable from here, e.g.
``from diagrams import simulate_trial, human_like, SensoryControllerParameters``.
They are loaded on first use, so ``import diagrams.parameters`` alone does not
import Drake.
"""

from __future__ import annotations

import importlib

#: public name -> module that defines it
_EXPORTS = {
    # parameters
    "LinkParameters": "diagrams.parameters", "PendulumParameters": "diagrams.parameters",
    "ALL_FREE": "diagrams.parameters", "CONTROLLED": "diagrams.parameters", "PSM3D": "diagrams.parameters",
    "GRM3D": "diagrams.parameters", "PLANAR": "diagrams.parameters", "DOF_NAMES": "diagrams.parameters",
    "human_like": "diagrams.parameters", "four_equal_links": "diagrams.parameters",
    "single_segment": "diagrams.parameters",
    # systems
    "KanePlant": "diagrams.systems.kane_plant", "KaneModel": "diagrams.systems.kane_plant",
    "inverse_dynamics": "diagrams.systems.kane_plant",
    "MultibodyTwin": "diagrams.systems.multibody_twin",
    "ShipMotionSource": "diagrams.systems.ship_motion_source",
    "SensoryController": "diagrams.systems.controllers",
    "SensoryControllerParameters": "diagrams.systems.controllers",
    "PSM3DController": "diagrams.systems.controllers",
    "JointSpringDamperController": "diagrams.systems.controllers",
    "LinearStateFeedbackController": "diagrams.systems.controllers",
    "distribution_from_inertia": "diagrams.systems.controllers",
    # wiring and runner
    "MakeSeaTrialDiagram": "diagrams.sea_trial", "simulate_trial": "diagrams.sea_trial",
    "TrialResult": "diagrams.sea_trial", "Fall": "diagrams.sea_trial",
    "IntegratorSettings": "diagrams.sea_trial", "make_plant": "diagrams.sea_trial",
    "evaluate_plant_outputs": "diagrams.sea_trial",
    # studies
    "stability_along_trial": "diagrams.studies.stability", "StabilityAnalysis": "diagrams.studies.stability",
    "linearize_closed_loop": "diagrams.studies.stability", "design_lqr": "diagrams.studies.stability",
    "operability_map": "diagrams.studies.operability", "OperabilityCase": "diagrams.studies.operability",
    "operability_polar": "diagrams.studies.operability", "judge_trial": "diagrams.studies.operability",
    "GrahamCriteria": "diagrams.studies.mii_criteria", "spectral_mii_rate": "diagrams.studies.mii_criteria",
    "space_needed_study": "diagrams.studies.space_needed",
    "Sweep": "diagrams.studies.sweep", "SweepCase": "diagrams.studies.sweep", "run_sweep": "diagrams.studies.sweep",
    # batch and tools
    "TrialSpec": "diagrams.sea_trial", "simulate_batch": "diagrams.sea_trial",
    "publish_trial": "diagrams.visualization", "export_trial_html": "diagrams.visualization",
    "start_meshcat": "diagrams.visualization", "AddPersonVisualizer": "diagrams.visualization",
    "write_osim_model": "diagrams.opensim_export", "write_motion": "diagrams.opensim_export",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'diagrams' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
