"""Do the gains' 95 % intervals hold the truth? A virtual crew generated and identified (sysid.coverage).

The crew (``sysid.coverage.draw_crew``, seed ``--seed``, which no test uses):
``--subjects`` persons, both error references alternating, masses 50-110 kg,
gains 1.2-6 m g h (ship-vertical from 1.8), rate factors 0.1-0.3 s, ankle
delays 0-150 ms, motor noise 0-4 N m, 2-6 trials of 60-120 s each at five
standing directions, each on its own sea (Hs 1-3 m, Tp 7-12 s, a deck point
within 10 m of midships). Every trial is simulated (the delayed, noisy person
on the Drake engine) and seen through the measurement chain
(``sysid.coverage.measured_response``: motion capture at 30 Hz with jitter,
Table 5.2's kinematics, the AHRS's noise and Table 3.1's filters).

Per subject, ``sysid.coverage.calibrated_gains`` (the parametric bootstrap by
simulation, ``--replicates`` resimulations) and, for comparison, the block
bootstrap's intervals of ``identify_gains``. Then the delay on
``--delayed`` motor-noise-free subjects with delays of 40-150 ms (seed
``--seed`` + 1, through the same measurement chain): the equation-error fit
(``identify_gains``), then the delay by output error
(``sysid.delay.identify_delay``: the delayed law simulated on the recorded
ship motion, its 95 % interval and whether the recordings determine it),
each subject's line with both; ``--only-delay`` runs that part alone. Every ``--plan-every``-th member's trials are also
planned (sysid.planning.plan_trials, their true person as the prior, on their
sea) and the plan's half-widths printed beside the achieved ones. Prints a
line per subject and last::

    subjects=N coverage=C block_coverage=B pooled_coverage=P gain_error_median=E delay_error_ms_max=D seconds=S

C (B): the smaller over k1 and k2 of the fraction of subjects whose
calibrated (block-bootstrap) 95 % interval holds the true gain (a subject who
stood but whose identified law fell in its resimulations counts as a miss); P: the same
for the pooled intervals (sysid.pooling, empirical Bayes over the crew); E: the median |corrected - true| / true
over subjects and both gains; D: the largest |delay - true| (ms) over the
noise-free delayed subjects, the delay by output error (the equation error's
alone, the largest gain and rate-factor errors with it, and D over the
subjects whose delay is determined are printed on the lines before); S: wall
time of everything, generation included, on ``--jobs`` processes.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import json
import os
import time
from pathlib import Path

import numpy as np

from sysid.coverage import CrewRanges, calibrated_gains, crew_responses, draw_crew
from sysid.delay import identify_delay
from sysid.identification import identify_gains
from sysid.planning import plan_trials
from sysid.pooling import pool_gains

import record  # benchmarks/record.py: the results document

GAINS = ("roll_gain", "pitch_gain")


def _truth(member) -> dict:
    c = member.person.controller
    return {"roll_gain": c.roll_gain, "pitch_gain": c.pitch_gain, "rate_factor": c.rate_factor,
            "delay": member.person.neural_delay}


def _identify(member, replicates: int) -> dict:
    """One crew member generated and identified (a worker's task)."""
    member, responses = crew_responses(member)
    calibrated = calibrated_gains(responses, replicates=replicates, seed=member.seed)
    return {"member": member, "calibrated": calibrated, "trials": len(responses),
            "minutes": sum(member.durations) / 60.0}


def _plan(member, replicates: int) -> dict:
    """The plan for a member's trials with their true person as the prior (the achieved widths' check)."""
    member, _ = crew_responses(dataclasses.replace(member, directions=member.directions[:1],
                                                   durations=member.durations[:1]))  # the person who stands
    person = dataclasses.replace(member.person, params=member.person.params.with_direction(member.directions[0]))
    plan = plan_trials(member.sea, person, float(np.mean(member.durations)), trials=len(member.durations),
                       replicates=replicates, seed=member.seed + 1)
    return {"plan": plan}


def _delay_only(member) -> dict:
    """A noise-free delayed member: the equation-error fit, then the delay by output error (sysid.delay)."""
    member, responses = crew_responses(member)
    fit = identify_gains(responses, bootstrap=0)
    return {"member": member, "equation_error": fit, "fit": identify_delay(responses, fit)}


def _pool_again(path: Path) -> int:
    """The pooled coverage of a crew saved by ``--save`` (sysid.pooling as it is now)."""
    os.environ["SHIPBALANCE_NO_RECORD"] = "1"  # a re-pooling is not the crew's benchmark
    rows = json.loads(path.read_text())
    coverage = []
    for g in GAINS:
        pooled = pool_gains([r["values"][g] for r in rows], [tuple(r["intervals"][g]) for r in rows],
                            [r["mgh"] for r in rows], [r["reference"] for r in rows])
        hits = [q.interval[0] <= r["truth"][g] <= q.interval[1] for q, r in zip(pooled, rows)]
        coverage.append(float(np.mean(hits)))
        print(f"{g}: pooled intervals hold {sum(hits)} of {len(rows)}; misses "
              f"{[r['name'] for r, h in zip(rows, hits) if not h]}")
    print(f"subjects={len(rows)} pooled_coverage={min(coverage):.3f}")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--subjects", type=int, default=20)
    parser.add_argument("--delayed", type=int, default=6, help="noise-free delayed subjects for the delay's bar")
    parser.add_argument("--only-delay", action="store_true",
                        help="only the noise-free delayed subjects (the delay's bar; --subjects and plans skipped)")
    parser.add_argument("--replicates", type=int, default=4)
    parser.add_argument("--seed", type=int, default=260)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--plan-every", type=int, default=5, help="plan every n-th member's trials (0: none)")
    parser.add_argument("--save", type=Path, default=None,
                        help="also write each subject's truth, calibrated values and intervals and m g h as JSON "
                             "(to pool the crew again without identifying it)")
    parser.add_argument("--pool-from", type=Path, default=None,
                        help="pool a crew saved by --save again and print its pooled coverage (nothing identified; "
                             "not recorded: the crew's own record stays)")
    args = parser.parse_args()
    if args.pool_from is not None:
        return _pool_again(args.pool_from)
    start = time.perf_counter()
    crew = [] if args.only_delay else draw_crew(args.subjects, args.seed)
    quiet = draw_crew(args.delayed, args.seed + 1, CrewRanges(neural_delay=(0.04, 0.15), motor_noise=(0.0, 0.0)))
    with concurrent.futures.ProcessPoolExecutor(args.jobs) as pool:
        jobs = [pool.submit(_identify, m, args.replicates) for m in crew]
        delay_jobs = [pool.submit(_delay_only, m) for m in quiet]
        planned = crew[::args.plan_every] if args.plan_every else []
        plan_jobs = {m.name: pool.submit(_plan, m, args.replicates) for m in planned}
        hits, block_hits, errors, used = {g: [] for g in GAINS}, {g: [] for g in GAINS}, [], 0
        rows = []
        for member, job in zip(crew, jobs):
            try:
                out = job.result()
            except Exception as error:  # a person who falls on their own sea: left out, said so
                print(f"{member.name}: left out ({type(error).__name__}: {error})")
                if "resimulations" in str(error):  # the crew member stood, the calibration failed: a miss
                    used += 1
                    for g in GAINS:
                        hits[g].append(False)
                        block_hits[g].append(False)
                continue
            used += 1
            member = out["member"]
            c, truth = out["calibrated"], _truth(member)
            line = [f"{member.name}: {member.person.controller.error_reference}, {out['trials']} trials, "
                    f"{out['minutes']:.1f} min, mass {member.person.params.total_mass:.0f} kg, delay "
                    f"{1e3 * truth['delay']:.0f} ms, noise {member.person.motor_noise:.1f} N m;"]
            for g in GAINS:
                low, high = c.intervals[g]
                inside = low <= truth[g] <= high
                b_low, b_high = c.fit.intervals[g]
                hits[g].append(inside)
                block_hits[g].append(b_low <= truth[g] <= b_high)
                errors.append(abs(c.values[g] / truth[g] - 1))
                line.append(f"{g} {100 * (c.values[g] / truth[g] - 1):+.1f} % (fit {100 * (getattr(c.fit, g) / truth[g] - 1):+.1f} %)"
                            f" 95 % +/-{50 * (high - low) / truth[g]:.1f} % {'holds' if inside else 'MISSES'}"
                            f" (block +/-{50 * (b_high - b_low) / truth[g]:.1f} %);")
            line.append(f"rate factor {c.values['rate_factor']:.3f} for {truth['rate_factor']:.3f}; delay "
                        f"{1e3 * c.values['delay']:.0f} ms")
            p = member.person.params
            rows.append((member, c, truth, p.total_mass * p.gravity * p.upright_com_height()))
            print(" ".join(line), flush=True)
        delay_errors, by_reference, ridge_errors, equation_errors, determined_errors = [], {}, [], [], []
        gain_errors, rate_errors, undetermined = [], [], []
        for member, job in zip(quiet, delay_jobs):
            try:
                out = job.result()
                delay_fit, member, ee = out["fit"], out["member"], out["equation_error"]
            except Exception as error:
                print(f"{member.name} (noise-free): left out ({type(error).__name__}: {error})")
                continue
            fit = delay_fit.identification
            truth = _truth(member)
            error_ = abs(fit.delay - truth["delay"])
            delay_errors.append(error_)
            equation_errors.append(abs(ee.delay - truth["delay"]))
            reference = member.person.controller.error_reference
            by_reference.setdefault(reference, []).append(error_)
            if fit.delay_determined:
                determined_errors.append(error_)
            else:
                undetermined.append(member.name)
            gain_errors += [abs(fit.roll_gain / truth["roll_gain"] - 1), abs(fit.pitch_gain / truth["pitch_gain"] - 1)]
            rate_errors.append(abs(fit.rate_factor / truth["rate_factor"] - 1))
            if reference == "ship_vertical":  # what the ship's band determines: rf - delay (README, issue 26)
                ridge_errors.append(abs((fit.rate_factor - fit.delay) - (truth["rate_factor"] - truth["delay"])))
            low, high = fit.delay_interval
            print(f"{member.name} (noise-free, {reference}): delay {1e3 * fit.delay:.0f} ms "
                  f"(95 % {1e3 * low:.0f}-{1e3 * high:.0f}, {'determined' if fit.delay_determined else 'NOT DETERMINED'}) "
                  f"for {1e3 * truth['delay']:.0f}; gains {100 * (fit.roll_gain / truth['roll_gain'] - 1):+.1f} %, "
                  f"{100 * (fit.pitch_gain / truth['pitch_gain'] - 1):+.1f} %; rate factor "
                  f"{100 * (fit.rate_factor / truth['rate_factor'] - 1):+.1f} %; equation error alone: delay "
                  f"{1e3 * ee.delay:.0f} ms, gains {100 * (ee.roll_gain / truth['roll_gain'] - 1):+.1f} %, "
                  f"{100 * (ee.pitch_gain / truth['pitch_gain'] - 1):+.1f} %, rate factor "
                  f"{100 * (ee.rate_factor / truth['rate_factor'] - 1):+.1f} %; {delay_fit.simulations} simulations",
                  flush=True)
        if args.save is not None:
            args.save.write_text(json.dumps([
                {"name": m.name, "reference": m.person.controller.error_reference, "mgh": mgh, "truth": t,
                 "values": {g: c.values[g] for g in GAINS}, "intervals": {g: list(c.intervals[g]) for g in GAINS}}
                for m, c, t, mgh in rows], indent=1))
        pooled_hits, shares = {g: [] for g in GAINS}, []
        if len(rows) >= 3:
            for g in GAINS:
                pooled = pool_gains([r[1].values[g] for r in rows], [r[1].intervals[g] for r in rows],
                                    [r[3] for r in rows], [r[0].person.controller.error_reference for r in rows])
                for (member, _, truth, _), q in zip(rows, pooled):
                    pooled_hits[g].append(q.interval[0] <= truth[g] <= q.interval[1])
                    shares.append(q.crew_share)
                    if q.crew_share > 0.05:
                        print(f"{member.name} {g}: pooled {100 * (q.value / truth[g] - 1):+.1f} % +/-"
                              f"{50 * (q.interval[1] - q.interval[0]) / truth[g]:.1f} %, "
                              f"{100 * q.crew_share:.0f} % from the crew")
            print(f"pooling: largest share from the crew {100 * max(shares):.0f} %, median {100 * np.median(shares):.1f} %")
        ratios = []
        for member, c, truth, _ in rows:
            if member.name not in plan_jobs:
                continue
            try:
                plan = plan_jobs[member.name].result()["plan"]
            except Exception as error:
                print(f"{member.name} plan: left out ({type(error).__name__}: {error})")
                continue
            for g in GAINS:
                achieved = (c.intervals[g][1] - c.intervals[g][0]) / 2 / truth[g]
                ratios.append(plan.half_width[g] / achieved)
                print(f"{member.name} plan {g}: +/-{100 * plan.half_width[g]:.1f} % planned, +/-{100 * achieved:.1f} % "
                      f"achieved; {plan.minutes_for[g]:.1f} min for +/-10 %")
    seconds = time.perf_counter() - start
    coverage = min(np.mean(hits[g]) for g in GAINS) if used else float("nan")
    block = min(np.mean(block_hits[g]) for g in GAINS) if used else float("nan")
    errors = errors or [float("nan")]
    pooled = min(np.mean(pooled_hits[g]) for g in GAINS) if pooled_hits["roll_gain"] else float("nan")
    print(f"plan_to_achieved_width_median={np.median(ratios) if ratios else float('nan'):.2f} "
          f"over {len(ratios)} gains")
    if delay_errors:
        print(f"delay by output error over {len(delay_errors)} noise-free subjects: gain_error_max="
              f"{max(gain_errors):.3f} rate_factor_error_max={max(rate_errors):.3f}; the equation error's delay alone: "
              f"delay_error_ms_max={1e3 * max(equation_errors):.1f}")
        print(f"delay_error_ms_max_determined={1e3 * max(determined_errors, default=np.nan):.1f} over "
              f"{len(determined_errors)} subjects whose delay the recordings determine; not determined: "
              f"{', '.join(undetermined) or 'none'}")
    for reference, errors_ in sorted(by_reference.items()):
        print(f"delay_error_ms_max_{reference}={1e3 * max(errors_):.1f} over {len(errors_)} noise-free subjects")
    if ridge_errors:
        print(f"ship_vertical_rate_factor_minus_delay_error_ms_max={1e3 * max(ridge_errors):.1f} (the combination "
              "the ship's band determines)")
    print(f"subjects={used} coverage={coverage:.3f} block_coverage={block:.3f} pooled_coverage={pooled:.3f} "
          f"gain_error_median={np.median(errors):.4f} delay_error_ms_max={1e3 * max(delay_errors, default=np.nan):.1f} "
          f"seconds={seconds:.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(record.run(main))
