"""Wall time of the 6-minute closed-loop sea trial: Kane plant vs MultibodyPlant twin.

Same diagram (bundled ship motion, sensory controller, human-like person at
0 degrees), same integrator (error-controlled RK3, accuracy 1e-4, states
logged at 100 Hz), one process.  The last line reads
``kane_s=<float> mbp_s=<float> realtime_factor=<float> ratio=<float>``, where
realtime_factor is simulated seconds per wall second for the Kane trial and
ratio is Kane wall time over the twin's.
"""

import numpy as np

from data_io.ship_motion import load_sample_ship_motion
from diagrams.systems.controllers import SensoryControllerParameters
from diagrams.parameters import human_like
from diagrams.sea_trial import IntegratorSettings, simulate_trial


def main():
    motion = load_sample_ship_motion()
    params = human_like()
    settings = IntegratorSettings(scheme="runge_kutta3", accuracy=1e-4)
    gains = SensoryControllerParameters()
    simulate_trial(motion, params, gains, duration=2.0, plant="kane", integrator=settings)  # warm-up
    simulate_trial(motion, params, gains, duration=2.0, plant="multibody", integrator=settings)
    kane = simulate_trial(motion, params, gains, plant="kane", integrator=settings)
    mbp = simulate_trial(motion, params, gains, plant="multibody", integrator=settings)
    duration = kane.time[-1] - kane.time[0]
    for r in (kane, mbp):
        print(f"{r.plant:>9}: {r.wall_time:7.2f} s wall for {duration:.0f} s simulated, {r.num_steps} steps, "
              f"fall={r.fall}")
    diff = np.abs(kane.positions - mbp.positions).max()
    print(f"largest angle difference between the two trials: {np.degrees(diff):.2e} deg")
    print(f"kane_s={kane.wall_time:.3f} mbp_s={mbp.wall_time:.3f} "
          f"realtime_factor={duration / kane.wall_time:.1f} ratio={kane.wall_time / mbp.wall_time:.3f}")


if __name__ == "__main__":
    main()
