"""Predicted MIIs against observed steps on the bundled sample sea trial's 90-degree trials (thesis section 3.6).

The pipeline's path (sysid.pipeline): every trial of the sample
processed, each subject identified from all their trials (mass, four-link
model, gains), each 90-degree trial simulated with its subject's model on
its own recorded ship motion; then
:func:`diagrams.studies.mii_criteria.trial_mii_comparison`: the model's
centre of force at the sole leaving the base of support measured from the
motion capture (predicted MIIs) against the motion capture's MII-candidate
steps (observed), a hit when a step starts within
:data:`~diagrams.studies.mii_criteria.MII_WINDOW` of a predicted exit; the
model's centre of force moved by the person's measured mean stance
(:func:`~diagrams.studies.mii_criteria.recorded_cof_offset`; the counts
without it are printed too).
The truth's steps (read only here, to judge) are printed beside them.

Prints one line per trial and last ``trials=N hits=H misses=M false_alarms=F``.
Run: ``python benchmarks/mii_sample.py [--workers N] [--study FOLDER]`` (a thesis-sized study from
``shipbalance synth`` has 16 trials at 90 degrees of 6 minutes each).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from diagrams.studies.mii_criteria import MII_WINDOW, trial_mii_comparison
from sysid.pipeline import identify_study, open_study, process_study, simulate_trials, subject_of_key, trial_key

import record  # benchmarks/record.py: the results document

DIRECTION_DEG = 90.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--study", default="sample",
                        help="a study folder written by shipbalance synth (default: the bundled sample)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    study = open_study(args.study)
    processed = process_study(study, workers=args.workers)
    models = identify_study(processed, bootstrap=0, workers=args.workers)
    keys = [key for key, p in processed.items() if abs(np.degrees(p.direction) - DIRECTION_DEG) < 1e-6]
    simulations = simulate_trials(models, processed, keys=keys, stability_interval=None, workers=args.workers)
    totals = {"hits": 0, "misses": 0, "false_alarms": 0}
    print(f"hit window: a step starting {MII_WINDOW[0]:+g}..{MII_WINDOW[1]:+g} s from a predicted exit")
    for key in keys:
        subject = subject_of_key(key)
        response, result = models[subject].responses[key], simulations[key].result
        raw = trial_mii_comparison(processed[key], response, result, stance_offset=False).summary()
        comparison = trial_mii_comparison(processed[key], response, result)
        row = comparison.summary()
        for name in totals:
            totals[name] += row[name]
        trial = next(t for t in study.trials if trial_key(t) == key)
        truth, _ = study.truth(trial)
        ahrs_clock = -truth["clock_offsets_to_true"]["ahrs"]  # the AHRS's own time = true time - its offset
        true_exits = [round(s["exit_time"] + ahrs_clock, 2) for s in truth["steps"]]
        support = comparison.support
        print(f"{key}: predicted {[round(e.start, 2) for e in comparison.predicted]} observed "
              f"{[round(s.start, 2) for s in comparison.observed]} (truth's exits {true_exits}) "
              f"hits={row['hits']} misses={row['misses']} false_alarms={row['false_alarms']} "
              f"delays {np.round(comparison.time_errors, 2).tolist()} s; stance offset "
              f"{np.round(comparison.offset, 3).tolist()} m (without it: hits={raw['hits']} misses={raw['misses']} "
              f"false_alarms={raw['false_alarms']}); support toe {support.toe:.3f} heel {support.heel:.3f} "
              f"half-width {support.half_width:.3f} m", flush=True)
    seconds = time.perf_counter() - start
    print(f"trials={len(keys)} hits={totals['hits']} misses={totals['misses']} "
          f"false_alarms={totals['false_alarms']} seconds={seconds:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(record.run(main))
