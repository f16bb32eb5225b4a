"""Identify every subject of the bundled sample sea trial from its recordings, against the truth.

Per subject: process the recordings (data_io.trial_processing), the subject's
model from them (mass from the load cell, geometry from the BVH), inverse
kinematics and dynamics, then the equation-error gains (sysid.identification)
and the thesis' Table 5.3 gains; both compared with the true k1, k2 that the
truth files (read only here, to judge) hold. With ``--refine`` the output-error
refinement too. Prints one line per subject and last::

    subjects=N gain_error_max=E thesis_error_max=T seconds=S

E and T are the largest |estimate - truth| / truth over subjects and axes;
S the wall time of processing and identification (not of reading the truth).

Before it, identifiability: each subject's equation-error gains (their own
error reference fixed) from only the first T seconds of every trial, and
with white noise of sigma mm added to every link CoM of the motion capture;
and what Table 5.3's published 952.76 N m/rad says about its subject, given
the ratio of the thesis' slope to m g h seen here.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from data_io.synthetic.sample import sample_study
from data_io.synthetic.study import read_study
from data_io.trial_processing import nav_motion, process_trial
from sysid.identification import identify_gains, refine_by_simulation, thesis_gains, trial_response
from sysid.personal import personal_parameters, subject_mass


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--refine", action="store_true", help="also refine each fit by output error (slower)")
    parser.add_argument("--study", default=None,
                        help="a study folder written by shipbalance-synth (default: the bundled sample)")
    parser.add_argument("--no-identifiability", action="store_true", help="skip the identifiability lines")
    args = parser.parse_args()
    study = sample_study() if args.study is None else read_study(args.study)
    subjects = sorted({t.subject for t in study.trials})
    worst, worst_thesis, spent = 0.0, 0.0, 0.0
    ratios, studies = [], []
    for subject in subjects:
        t0 = time.perf_counter()
        trials = [t for t in study.trials if t.subject == subject]
        nav = nav_motion(study.nav_logs(subject), study.platform["nav"])
        processed = [process_trial(t, study.platform, nav=nav) for t in trials]
        mass = subject_mass(processed).mass
        params = personal_parameters(processed, mass)
        responses = [trial_response(p, params) for p in processed]
        fit = identify_gains(responses)
        roll, pitch = thesis_gains(responses)
        refined = refine_by_simulation(responses, fit) if args.refine else None
        spent += time.perf_counter() - t0
        print(f"{subject}: {len(trials)} trials of {np.ptp(processed[0].capture_time):.0f} s identified in "
              f"{time.perf_counter() - t0:.1f} s", flush=True)
        truth = study.subject_truth(subject)
        true = (truth["balance"]["roll_gain"], truth["balance"]["pitch_gain"])
        errors = [fit.roll_gain / true[0] - 1, fit.pitch_gain / true[1] - 1]
        thesis = [roll.gain / true[0] - 1, pitch.gain / true[1] - 1]
        worst = max(worst, *map(abs, errors))
        worst_thesis = max(worst_thesis, *map(abs, thesis))
        line = (f"{subject} ({truth['balance']['kind']}, {truth['balance']['error_reference']}): "
                f"true k1={true[0]:.0f} k2={true[1]:.0f} m_g_h={truth['mgh']:.0f} mass={truth['mass']:.1f}/"
                f"{mass:.1f} kg | identified {fit.error_reference} k1={fit.roll_gain:.0f} "
                f"[{fit.intervals['roll_gain'][0]:.0f}, {fit.intervals['roll_gain'][1]:.0f}] "
                f"k2={fit.pitch_gain:.0f} [{fit.intervals['pitch_gain'][0]:.0f}, {fit.intervals['pitch_gain'][1]:.0f}] "
                f"rf={fit.rate_factor:.3f} (true {truth['balance']['rate_factor']:.3f}) "
                f"error={errors[0]:+.3f}/{errors[1]:+.3f} | thesis k1={roll.gain:.0f} k2={pitch.gain:.0f} "
                f"error={thesis[0]:+.3f}/{thesis[1]:+.3f}")
        if refined is not None:
            line += (f" | refined k1={refined.roll_gain:.0f} k2={refined.pitch_gain:.0f} "
                     f"rf={refined.rate_factor:.3f}")
        print(line, flush=True)
        ratios += [roll.gain / truth["mgh"], pitch.gain / truth["mgh"]]
        studies.append((subject, processed, params, fit.error_reference, true))
    for subject, processed, params, reference, true in ([] if args.no_identifiability else studies):
        for seconds in (15.0, 30.0, None):
            responses = [trial_response(p, params) for p in processed]
            if seconds is not None:
                responses = [dataclasses.replace(r, valid=r.valid & (r.time < r.time[r.valid][0] + seconds))
                             for r in responses]
            fit = identify_gains(responses, error_reference=reference, bootstrap=0)
            print(f"identifiability {subject}: first {seconds or 'all'} s of each trial: "
                  f"error={fit.roll_gain / true[0] - 1:+.3f}/{fit.pitch_gain / true[1] - 1:+.3f}", flush=True)
        rng = np.random.default_rng(7)
        for sigma in (1.0, 3.0, 10.0):
            noisy = [dataclasses.replace(p, link_coms=p.link_coms + rng.normal(0.0, sigma * 1e-3, p.link_coms.shape))
                     for p in processed]
            fit = identify_gains([trial_response(p, params) for p in noisy], error_reference=reference, bootstrap=0)
            print(f"identifiability {subject}: link CoMs + {sigma:g} mm white noise: "
                  f"error={fit.roll_gain / true[0] - 1:+.3f}/{fit.pitch_gain / true[1] - 1:+.3f}", flush=True)
    low, high = min(ratios), max(ratios)
    print(f"Table 5.3: the thesis' slope was {low:.2f}-{high:.2f} x m g h here, so its 952.76 N m/rad says "
          f"m g h = {952.76 / high:.0f}-{952.76 / low:.0f} N m/rad (e.g. {952.76 / high / 9.807 / 0.94:.0f}-"
          f"{952.76 / low / 9.807 / 0.94:.0f} kg with the CoM 0.94 m above the ankle) and nothing about the "
          "subject's gains", flush=True)
    print(f"subjects={len(subjects)} gain_error_max={worst:.3f} thesis_error_max={worst_thesis:.3f} "
          f"seconds={spent:.2f}")


if __name__ == "__main__":
    main()
