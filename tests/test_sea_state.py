"""Sea states, RAOs and generated ship motion: moments, variances, spectral peaks, exactness."""

from __future__ import annotations


import numpy as np
import pytest
from scipy import integrate, signal
from scipy.special import gamma as gamma_function

from data_io.sea_state import (
    DOF_NAMES,
    HarmonicMotion,
    ResponseAmplitudeOperator,
    SeaState,
    SmallShipParticulars,
    encounter_frequency,
    generate_ship_motion,
    generate_wave_elevation,
    generic_small_ship_rao,
    ship_motion_harmonics,
)
from data_io.frames import GRAVITY
from data_io.ship_motion import ShipMotion, bryant_rate_matrix

SEA = SeaState(significant_wave_height=3.0, peak_period=9.5, peak_enhancement=3.3)
SHIP = SmallShipParticulars()
THREE_HOURS = 3 * 3600.0
SAMPLE_RATE = 4.0  # Hz: enough for the variances and spectra of wave-frequency motion
# (speed m/s, heading deg): beam seas at rest, bow-quartering head seas under way, and
# following seas whose encounter frequency folds over (omega > g / (U cos beta) maps to
# negative encounter frequencies) with the stationary point g / (2 U) = 2.5 omega_p.
CASES = [(0.0, 90.0), (5.0, 150.0), (3.0, 0.0)]


def moment(sea: SeaState, n: int) -> float:
    """Spectral moment m_n = int w^n S(w) dw by adaptive quadrature."""
    wp = sea.peak_frequency
    edges = [0.0, 0.5 * wp, wp, 1.5 * wp, 4 * wp, np.inf]
    return sum(
        integrate.quad(lambda w: w**n * sea.spectral_density(np.array([w]))[0], a, b,
                       epsabs=0, epsrel=1e-11, limit=200)[0]
        for a, b in zip(edges[:-1], edges[1:])
    )  # fmt: skip


def dense_wave_grid(sea: SeaState) -> np.ndarray:
    return np.linspace(1e-3, 12 * sea.peak_frequency, 400_001)


@pytest.fixture(scope="module")
def realisations():
    """3-hour realisations per case: DOF time series (N, 6), wave elevation, RAO."""
    out = {}
    time = np.arange(int(THREE_HOURS * SAMPLE_RATE) + 1) / SAMPLE_RATE
    for speed, heading_deg in CASES:
        heading = np.radians(heading_deg)
        rao = generic_small_ship_rao(SHIP, speed=speed, heading=heading)
        harmonic = ship_motion_harmonics(SEA, rao, speed=speed, heading=heading, seed=3)
        dofs = harmonic.dof_derivatives(time)[0]
        eta = generate_wave_elevation(SEA, time, speed=speed, heading=heading, seed=3)
        out[(speed, heading_deg)] = (dofs, eta, rao)
    return out


# -- the spectrum ------------------------------------------------------------


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 7.0])
def test_zeroth_moment_is_hs_over_4_squared(gamma):
    sea = SeaState(2.5, 8.0, gamma)
    assert moment(sea, 0) == pytest.approx((2.5 / 4) ** 2, rel=1e-8)


def test_pierson_moskowitz_needs_no_normalisation_and_has_its_analytic_periods():
    """For S ~ w^-5 exp(-5/4 (wp/w)^4): Tz = Tp / (5 pi / 4)^(1/4), T1 = Tp / ((5/4)^(1/4) Gamma(3/4))."""
    sea = SeaState(4.0, 12.0, 1.0)
    assert sea.normalisation == 1.0
    m0, m1, m2 = (moment(sea, n) for n in range(3))
    assert m0 == pytest.approx(1.0, rel=1e-9)
    assert 2 * np.pi * np.sqrt(m0 / m2) == pytest.approx(12.0 / (1.25 * np.pi) ** 0.25, rel=1e-7)
    assert 2 * np.pi * m0 / m1 == pytest.approx(12.0 / (1.25**0.25 * gamma_function(0.75)), rel=1e-7)


@pytest.mark.parametrize("gamma", [1.0, 3.3, 5.0])
def test_jonswap_periods_match_dnv_rp_c205(gamma):
    """DNV-RP-C205 (3.5.5.5) fits: Tz/Tp and T1/Tp as cubics in gamma (accurate to ~0.5 %)."""
    sea = SeaState(3.0, 10.0, gamma)
    m0, m1, m2 = (moment(sea, n) for n in range(3))
    tz = 0.6673 + 0.05037 * gamma - 0.006230 * gamma**2 + 0.0003341 * gamma**3
    t1 = 0.7303 + 0.04936 * gamma - 0.006556 * gamma**2 + 0.0003610 * gamma**3
    assert 2 * np.pi * np.sqrt(m0 / m2) / 10.0 == pytest.approx(tz, rel=5e-3)
    assert 2 * np.pi * m0 / m1 / 10.0 == pytest.approx(t1, rel=5e-3)


def test_normalisation_is_close_to_dnv_approximation():
    for gamma in (2.0, 3.3, 5.0):
        assert SeaState(3.0, 10.0, gamma).normalisation == pytest.approx(1 - 0.287 * np.log(gamma), rel=0.015)


@pytest.mark.parametrize("gamma", [1.0, 3.3])
def test_spectrum_peaks_at_the_peak_frequency(gamma):
    sea = SeaState(3.0, 9.5, gamma)
    w = dense_wave_grid(sea)
    assert w[np.argmax(sea.spectral_density(w))] == pytest.approx(2 * np.pi / 9.5, rel=1e-4)


def test_encounter_frequency():
    w = np.array([0.3, 0.6, 1.2])
    np.testing.assert_allclose(encounter_frequency(w, 5.0, np.pi / 2), w, atol=1e-15)  # beam seas
    np.testing.assert_allclose(encounter_frequency(w, 5.0, np.pi), w + w**2 * 5.0 / GRAVITY)  # head
    # following seas: waves overtaken at w = g / U have zero encounter frequency
    assert encounter_frequency(GRAVITY / 5.0, 5.0, 0.0) == pytest.approx(0.0, abs=1e-15)


# -- the generic RAO ---------------------------------------------------------


def test_generic_rao_long_wave_limits():
    beta = np.radians(50.0)
    w = np.array([0.02, 0.04])
    k = w[0] ** 2 / GRAVITY
    amplitude = np.abs(generic_small_ship_rao(SHIP, speed=0.0, heading=beta, frequency=w)(w))[0]
    expected = [k * np.sin(beta), k * np.cos(beta), k * np.sin(beta) * np.cos(beta),
                np.cos(beta), np.sin(beta), 1.0]  # fmt: skip
    np.testing.assert_allclose(amplitude, expected, rtol=1e-3)


def test_generic_roll_rao_is_a_damped_oscillator_at_resonance():
    """Beam seas at rest: |H_roll(w_n)| = (wave slope x averaging x Smith) / (2 zeta)."""
    wn = 2 * np.pi / SHIP.roll_natural_period
    k = wn**2 / GRAVITY
    x = k * SHIP.beam / 2
    static = k * 3 * (np.sin(x) - x * np.cos(x)) / x**3 * np.exp(-k * SHIP.draft)
    rao = generic_small_ship_rao(SHIP, speed=0.0, heading=np.pi / 2, frequency=np.array([wn, 2 * wn]))
    H = rao(np.array([wn]))[0]
    assert abs(H[0]) == pytest.approx(static / (2 * SHIP.roll_damping_ratio), rel=1e-9)
    # the slope to port leads eta by pi/2 (waves from port), resonance lags by pi/2
    assert np.angle(H[0]) == pytest.approx(0.0, abs=1e-9)


def test_rao_table_interpolates_and_is_zero_outside():
    w = np.array([0.2, 0.4, 0.8])
    amplitude = np.tile([[1.0], [2.0], [4.0]], (1, 6))
    phase = np.tile([[0.0], [np.pi - 0.1], [-np.pi + 0.1]], (1, 6))  # unwrapped: 0, pi-0.1, pi+0.1
    rao = ResponseAmplitudeOperator(w, amplitude, phase)
    H = rao(np.array([0.3, 0.6, 1.0]))
    assert abs(H[0, 0]) == pytest.approx(1.5) and np.angle(H[1, 0]) == pytest.approx(np.pi, abs=1e-12)
    assert abs(H[2, 0]) == 0.0


# -- realisations -------------------------------------------------------------


@pytest.mark.parametrize("case", CASES)
def test_wave_elevation_variance_is_hs_over_4_squared(realisations, case):
    eta = realisations[case][1]
    assert eta.var() == pytest.approx((SEA.significant_wave_height / 4) ** 2, rel=0.02)


@pytest.mark.parametrize("case", CASES)
def test_dof_variance_is_rao_squared_times_spectrum_integral(realisations, case):
    """var x_j = int |H_j(w)|^2 S(w) dw over wave frequency, within 2 % over 3 hours."""
    dofs, _, rao = realisations[case]
    w = dense_wave_grid(SEA)
    theory = np.trapezoid(np.abs(rao(w)) ** 2 * SEA.spectral_density(w)[:, None], w, axis=0)
    significant = theory > 1e-12  # DOFs the heading excites (cos or sin of it is not 0)
    assert significant.sum() >= 3
    np.testing.assert_allclose(dofs.var(axis=0)[significant], theory[significant], rtol=0.02,
                               err_msg=str([n for n, s in zip(DOF_NAMES, significant) if s]))  # fmt: skip


@pytest.mark.parametrize("case", [(0.0, 90.0), (5.0, 150.0)])
def test_motion_spectrum_peaks_where_theory_puts_it(realisations, case):
    """Welch peak (parabolic refinement) vs argmax of S_j(w_e) = |H_j|^2 S(w) / |dw_e/dw|."""
    speed, heading_deg = case
    heading = np.radians(heading_deg)
    dofs, eta, rao = realisations[case]
    w = dense_wave_grid(SEA)
    jacobian = np.abs(1 - 2 * w * speed * np.cos(heading) / GRAVITY)
    w_e = encounter_frequency(w, speed, heading)
    series = np.column_stack([dofs, eta])
    response = np.column_stack([np.abs(rao(w)) ** 2, np.ones_like(w)]) * SEA.spectral_density(w)[:, None]
    f, power = signal.welch(series, fs=SAMPLE_RATE, nperseg=2048, axis=0)
    df = f[1] - f[0]
    columns = [0, 5, 6] if heading_deg == 90.0 else [0, 1, 5, 6]  # roll, (pitch), heave, eta
    for j in columns:
        theory = w_e[np.argmax(response[:, j] / jacobian)]
        i = np.argmax(power[:, j])
        y0, y1, y2 = np.log(power[i - 1 : i + 2, j])
        peak = 2 * np.pi * (f[i] + df * 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2))
        assert peak == pytest.approx(theory, rel=0.03), (j, peak, theory)


def test_same_seed_same_motion_other_seed_other_motion():
    kwargs = dict(speed=4.0, heading=2.0)
    a = generate_ship_motion(SEA, SHIP, 60.0, 10.0, seed=5, **kwargs)
    b = generate_ship_motion(SEA, SHIP, 60.0, 10.0, seed=5, **kwargs)
    c = generate_ship_motion(SEA, SHIP, 60.0, 10.0, seed=6, **kwargs)
    assert np.array_equal(a.as_vector_array(), b.as_vector_array())
    assert np.abs(a.angles - c.angles).max() > 1e-3


def test_unit_heave_rao_table_reproduces_the_wave_elevation():
    """A user's RAO table flows through unchanged: heave = eta for H_heave = 1."""
    w = np.linspace(0.05, 6.0, 50)
    amplitude = np.zeros((50, 6))
    amplitude[:, 5] = 1.0
    rao = ResponseAmplitudeOperator(w, amplitude, np.zeros((50, 6)), speed=2.0, heading=2.5)
    time = np.arange(0.0, 120.0, 0.1)
    harmonic = ship_motion_harmonics(SEA, rao, speed=2.0, heading=2.5, seed=9)
    eta = generate_wave_elevation(SEA, time, speed=2.0, heading=2.5, seed=9)
    np.testing.assert_allclose(harmonic.dof_derivatives(time)[0][:, 5], eta, atol=1e-12)
    with pytest.raises(ValueError, match="speed"):
        ship_motion_harmonics(SEA, rao, speed=3.0, heading=2.5, seed=9)
    narrow = ResponseAmplitudeOperator(w[:10], amplitude[:10], np.zeros((10, 6)))
    with pytest.raises(ValueError, match="uncovered"):
        ship_motion_harmonics(SEA, narrow, speed=2.0, heading=2.5, seed=9)


def test_generated_derivatives_are_exact():
    """Angular velocity E(theta) theta_dot with analytic theta_dot; translational
    acceleration R^T x_ddot; both against O(h^4)-accurate numerical derivatives."""
    harmonic = ship_motion_harmonics(SEA, SHIP, speed=4.0, heading=2.4, seed=1)
    time = np.linspace(10.0, 70.0, 61)
    motion = harmonic.evaluate(time)
    h = 1e-3
    theta = [harmonic.dof_derivatives(time + k * h)[0] for k in (-2, -1, 1, 2)]
    rate = (theta[0] - 8 * theta[1] + 8 * theta[2] - theta[3]) / (12 * h)
    omega = np.einsum("nij,nj->ni", bryant_rate_matrix(motion.angles), rate[:, :3])
    np.testing.assert_allclose(motion.angular_velocity, omega, atol=1e-10)
    omegas = [harmonic.evaluate(time + k * h).angular_velocity for k in (-2, -1, 1, 2)]
    alpha = (omegas[0] - 8 * omegas[1] + 8 * omegas[2] - omegas[3]) / (12 * h)
    np.testing.assert_allclose(motion.angular_acceleration, alpha, atol=1e-9)


def test_single_harmonic_is_analytic():
    A, w, phi = 0.1, 0.7, 0.3
    t = np.linspace(0.0, 20.0, 201)
    roll = HarmonicMotion.per_dof(roll=([A], [w], [phi])).evaluate(t)
    np.testing.assert_allclose(roll.angles[:, 0], A * np.cos(w * t + phi), atol=1e-15)
    np.testing.assert_allclose(roll.angular_velocity[:, 0], -A * w * np.sin(w * t + phi), atol=1e-15)
    np.testing.assert_allclose(roll.angular_acceleration[:, 0], -A * w**2 * np.cos(w * t + phi), atol=1e-15)
    heave = HarmonicMotion.per_dof(heave=([2.0], [0.5], [0.0])).evaluate(t)
    np.testing.assert_allclose(heave.acceleration[:, 2], -2.0 * 0.25 * np.cos(0.5 * t), atol=1e-15)
    # heave seen from a rolled ship: a_S = R_0S^T (0, 0, z_ddot)
    both = HarmonicMotion.per_dof(roll=([A], [w], [phi]), heave=([2.0], [0.5], [0.0])).evaluate(t)
    z_ddot = -0.5 * np.cos(0.5 * t)
    np.testing.assert_allclose(both.acceleration[:, 1], np.sin(both.angles[:, 0]) * z_ddot, atol=1e-15)
    np.testing.assert_allclose(both.acceleration[:, 2], np.cos(both.angles[:, 0]) * z_ddot, atol=1e-15)


def test_six_minutes_at_100_hz_has_every_sample():
    """Speed is measured by benchmarks/sea_state_generation.py, not here."""
    motion = generate_ship_motion(SeaState(2.0, 8.0), SHIP, 360.0, 100.0, speed=4.0, heading=2.4, seed=0)
    assert isinstance(motion, ShipMotion) and len(motion) == 36001
    assert motion.time[-1] == pytest.approx(360.0)


def test_rao_from_a_seakeeping_table_in_degrees_periods_and_encounter_frequency():
    """The same RAO given in deg/m and deg against encounter period (head seas) equals the
    generic RAO at wave frequency."""
    speed, heading = 5.0, np.radians(160.0)
    w = np.linspace(0.2, 2.5, 400)
    generic = generic_small_ship_rao(SHIP, speed=speed, heading=heading, frequency=w)
    w_e = encounter_frequency(w, speed, heading)
    amplitude = np.array(generic.amplitude)
    amplitude[:, :3] = np.degrees(amplitude[:, :3])
    table = ResponseAmplitudeOperator.from_table(
        2 * np.pi / w_e, amplitude, np.degrees(generic.phase), frequency_unit="s",
        frequency_kind="encounter", angle_unit="deg", phase_unit="deg", speed=speed, heading=heading,
    )  # fmt: skip
    np.testing.assert_allclose(table.frequency, w, rtol=1e-12)
    probe = np.linspace(0.3, 2.4, 50)
    np.testing.assert_allclose(table(probe), generic(probe), atol=1e-12)
    with pytest.raises(ValueError, match="following seas"):
        ResponseAmplitudeOperator.from_table(w_e, amplitude, generic.phase, frequency_kind="encounter",
                                             speed=speed, heading=0.3)  # fmt: skip


def test_fast_uniform_evaluation_equals_direct_evaluation():
    """The block product exp(i w (t0 + k h)) used on uniform time equals exp(i w t) per sample."""
    harmonic = ship_motion_harmonics(SEA, SHIP, speed=4.0, heading=2.4, seed=2)
    time = 100.0 + np.arange(20_000) * 0.05  # spans several blocks
    fast = harmonic.dof_derivatives(time)
    picks = np.arange(0, time.size, 997)
    direct = np.stack([harmonic.dof_derivatives(time[i : i + 1])[:, 0] for i in picks], axis=1)
    np.testing.assert_allclose(fast[:, picks], direct, rtol=0, atol=1e-11)


def test_roll_rao_is_the_causal_oscillator_response_in_following_seas():
    """Where waves overtake the ship (w_e < 0) the roll response Re(H e^{i w_e t}) must solve
    y'' + 2 zeta w_n y' + w_n^2 y = w_n^2 x(t) for the quasi-static excitation x (the RAO of
    a ship with w_n -> infinity), with the signed w_e."""
    speed, heading = 6.0, np.radians(20.0)
    w = np.linspace(1.2, 3.0, 40)  # encounter frequencies from positive to negative
    w_e = encounter_frequency(w, speed, heading)
    assert w_e.min() < 0 < w_e.max()
    H = generic_small_ship_rao(SHIP, speed=speed, heading=heading, frequency=w)(w)[:, 0]
    still = SmallShipParticulars(roll_natural_period=1e-12)  # w_n -> infinity: quasi-static
    X = generic_small_ship_rao(still, speed=speed, heading=heading, frequency=w)(w)[:, 0]
    wn, zeta = 2 * np.pi / SHIP.roll_natural_period, SHIP.roll_damping_ratio
    # the ODE for y = Re(H e^{i w_e t}): (-w_e^2 + 2 i zeta wn w_e + wn^2) H = wn^2 X
    np.testing.assert_allclose((-(w_e**2) + 2j * zeta * wn * w_e + wn**2) * H, wn**2 * X,
                               rtol=1e-9, atol=1e-15)  # fmt: skip
