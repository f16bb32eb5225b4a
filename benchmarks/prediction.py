"""The pipeline judged on persons who are not the model, by what it predicts on trials it has not seen.

For every subject of the study whose truth says they are not the fitted model (``balance.kind`` other
than ``"model"``: the bundled ``off_model`` subject02, and ``independent`` persons when the study has
them; the truth read only to choose them), :func:`sysid.prediction.leave_one_trial_out`: identified
from all their trials but one (the pipeline's identification with its checks), the held-out trial
predicted by the identified model (its pivot: the mean posture), by the same model with Table 5.3's
gains, and by Graham's rigid block; scored on CoM-angle sway (RMS, r), mean posture, centre-of-force
excursions and MII steps (:func:`sysid.prediction.person_scores`).

Prints one line per held-out trial and model, one per person, and last
``persons=N sway_r_min=R posture_error_deg_max=P mii_hit_rate_min=H beats_thesis=K/N beats_graham=G/N
seconds=S``: R the smallest of the persons' median held-out r (dominant axis) of the identified model,
P the largest |mean CoM-angle error| (deg) of any held-out trial, H the smallest MII hit rate over the
persons who step (nan when none does), K and G the persons for whom the identified model beats the
baseline (smaller pooled sway RMS, no more MII misses plus false alarms). A trial the processing cannot
read is printed and left out; a person with fewer than two trials left is printed and not judged.
Run: ``python benchmarks/prediction.py [--study FOLDER] [--workers N] [--include-model]``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from sysid.prediction import MODELS, leave_one_trial_out_study, person_scores
from sysid.pipeline import open_study, process_study, subject_of_key

import record  # benchmarks/record.py: the results document


def _kinds(study) -> dict:
    """{subject: balance kind} from the study's truth (``truth/<subject>.json``)."""
    out = {}
    for subject in sorted({t.subject for t in study.trials}):
        path = study.folder / "truth" / f"{subject}.json"
        out[subject] = json.loads(path.read_text())["balance"].get("kind", "model") if path.is_file() else "unknown"
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", default="sample", help="a study folder (default: the bundled sample)")
    parser.add_argument("--workers", type=int, default=2,
                        help="worker processes for the processing and the held-out folds (default 2)")
    parser.add_argument("--bootstrap", type=int, default=50, help="bootstrap resamples of each fit (default 50)")
    parser.add_argument("--include-model", action="store_true",
                        help="also the on-model subjects (printed, not counted in the last line)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    study = open_study(args.study)
    kinds = _kinds(study)
    chosen = [s for s, k in kinds.items() if k != "model" or args.include_model]
    failures = []
    processed = process_study(study, subjects=chosen, workers=args.workers, failures=failures)
    for failure in failures:  # recordings the processing cannot place or read: said, and left out
        print(f"left out: {failure.key}: {failure.message}", flush=True)
    counted, lines = [], []
    # every person's folds on one pool of the workers (each fold identifies its person on the other trials)
    folds = leave_one_trial_out_study(processed, chosen, bootstrap=args.bootstrap, workers=args.workers)
    for subject in chosen:
        held_out = folds[subject]
        if not held_out:
            trials = [k for k in processed if subject_of_key(k) == subject]
            print(f"{subject} ({kinds[subject]}): {len(trials)} trial(s) processed, none to hold out: not judged",
                  flush=True)
            continue
        for h in held_out:
            model = h["model"]
            notes = ",".join(sorted({w.code for w in model.warnings})) or "none"
            for name in MODELS:
                p = h["predictions"][name]
                print(f"  {h['trial']} {name:>10}: sway RMS {np.degrees(p.sway_rms[0]):.3f},"
                      f"{np.degrees(p.sway_rms[1]):.3f} deg (recorded {np.degrees(p.recorded_sway[0]):.3f},"
                      f"{np.degrees(p.recorded_sway[1]):.3f}) r {p.correlation[0]:+.3f},{p.correlation[1]:+.3f} "
                      f"mean err {np.degrees(p.mean_error[0]):+.3f},{np.degrees(p.mean_error[1]):+.3f} deg "
                      f"CoF RMS {1000 * p.cof_excursion[0]:.1f},{1000 * p.cof_excursion[1]:.1f} mm (recorded "
                      f"{1000 * p.recorded_cof_excursion[0]:.1f},{1000 * p.recorded_cof_excursion[1]:.1f}; error "
                      f"{1000 * p.cof_error[0]:.1f},{1000 * p.cof_error[1]:.1f}) MII hits={p.hits} misses={p.misses} "
                      f"false_alarms={p.false_alarms}" + (" FELL" if p.fell else "")
                      + (f" | fit k={model.controller.roll_gain:.0f}/{model.controller.pitch_gain:.0f} "
                         f"thesis {model.thesis_gains[0]:.0f}/{model.thesis_gains[1]:.0f} pivot "
                         f"{100 * model.pivot[0]:.1f},{100 * model.pivot[1]:.1f} cm identified={model.identified} "
                         f"warnings={notes}" if name == "identified" else ""), flush=True)
        scores = person_scores(held_out)
        if kinds[subject] != "model":
            counted.append(scores)
        parts = [f"{name} sway_rms={s['sway_rms_deg']:.3f}deg r={s['sway_r']:.3f} posture={s['posture_error_deg']:.3f}deg "
                 f"cof_error={1000 * s['cof_error_m']:.1f}mm mii={s['hits']}/{s['misses']}/{s['false_alarms']}"
                 for name, s in ((n, scores[n]) for n in MODELS)]
        line = (f"{subject} ({kinds[subject]}, {len(held_out)} held out): " + " | ".join(parts)
                + f" beats_thesis={scores['beats_thesis']} beats_graham={scores['beats_graham']}")
        lines.append(line)
        print(line, flush=True)
    seconds = time.perf_counter() - start
    n = len(counted)
    rates = [s["identified"]["hit_rate"] for s in counted if np.isfinite(s["identified"]["hit_rate"])]
    print(f"persons={n} sway_r_min={min((s['identified']['sway_r'] for s in counted), default=float('nan')):.3f} "
          f"posture_error_deg_max={max((s['identified']['posture_error_deg'] for s in counted), default=float('nan')):.3f} "
          f"mii_hit_rate_min={min(rates) if rates else float('nan'):.3f} "
          f"beats_thesis={sum(s['beats_thesis'] for s in counted)}/{n} "
          f"beats_graham={sum(s['beats_graham'] for s in counted)}/{n} seconds={seconds:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(record.run(main))
