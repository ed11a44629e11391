"""tcscframe.grid.loads: the ZIP load's current, power and analytic partial derivatives
(against central differences), PST's load_con shares and PSS/E's load record conversion
(against the polynomial written out by hand)."""

import numpy as np
import pytest

from tcscframe.grid.loads import ZipLoads, ZipShares

RNG = np.random.default_rng(22)


def _random_loads(n=6):
    p, q = RNG.uniform(0.2, 4.0, n), RNG.uniform(-1.0, 2.0, n)
    v0 = RNG.uniform(0.92, 1.06, n)
    power, current = RNG.uniform(0, 0.5, n), RNG.uniform(0, 0.5, n)
    shares = ZipShares.with_impedance_rest(power, current, power[::-1], current[::-1])
    return ZipLoads.from_powers(np.arange(n), p, q, v0, shares), p, q, v0, shares


def _voltages(n=6):
    return RNG.uniform(0.8, 1.1, n) * np.exp(1j * RNG.uniform(-0.6, 0.6, n))


@pytest.mark.parametrize("impedance", [True, False])
def test_partials_against_central_differences(impedance):
    loads = _random_loads()[0]
    v = _voltages()
    d_re, d_im = loads.partials(v, impedance)
    h = 1e-6
    for dv, analytic in ((h, d_re), (1j * h, d_im)):
        numeric = (loads.currents(v + dv, impedance) - loads.currents(v - dv, impedance)) / (2 * h)
        np.testing.assert_allclose(analytic, numeric, rtol=1e-8, atol=1e-9)
    block = loads.real_jacobian(v, impedance)
    np.testing.assert_array_equal(block[:, 0, 0], d_re.real)
    np.testing.assert_array_equal(block[:, 0, 1], d_im.real)
    np.testing.assert_array_equal(block[:, 1, 0], d_re.imag)
    np.testing.assert_array_equal(block[:, 1, 1], d_im.imag)


def test_power_is_the_polynomial_in_the_voltage_magnitude():
    loads, p, q, v0, s = _random_loads()
    angle = np.exp(1j * RNG.uniform(-1, 1, p.size))
    np.testing.assert_allclose(loads.powers(v0 * angle), p + 1j * q, rtol=1e-13)
    for ratio in (0.7, 0.95, 1.08):
        expected = (p * (s.p_impedance * ratio ** 2 + s.p_current * ratio + s.p_power)
                    + 1j * q * (s.q_impedance * ratio ** 2 + s.q_current * ratio + s.q_power))
        np.testing.assert_allclose(loads.powers(ratio * v0 * angle), expected, rtol=1e-13)
    # the impedance part alone is the shunt admittance c_z
    v = _voltages()
    np.testing.assert_allclose(loads.currents(v) - loads.currents(v, impedance=False),
                               loads.impedance * v, rtol=1e-14)


def test_pst_load_con_shares_leave_the_rest_constant_impedance():
    s = ZipShares.with_impedance_rest([0.0, 0.5], [0.5, 0.2], [0.1, 0.0], [0.0, 0.3])
    np.testing.assert_allclose(s.p_impedance, [0.5, 0.3])
    np.testing.assert_allclose(s.q_impedance, [0.9, 0.7])


def test_psse_load_record_parts():
    """PL + jQL constant power, IP + jIQ constant current, YP + jYQ constant admittance in MW
    and Mvar at 1 pu, YQ negative for an inductive load."""
    loads = ZipLoads.from_psse([3], pl=50.0, ql=20.0, ip=30.0, iq=10.0, yp=20.0, yq=-15.0)
    for v in (1.0, 0.9, 1.05):
        expected = ((50.0 + 30.0 * v + 20.0 * v ** 2)
                    + 1j * (20.0 + 10.0 * v + 15.0 * v ** 2)) / 100.0
        voltage = v * np.exp(0.3j)
        assert loads.powers(np.array([voltage]))[0] == pytest.approx(expected, rel=1e-13)
    assert loads.impedance[0] == pytest.approx(0.2 - 0.15j)     # G + jB, inductive B < 0


def test_scaling_multiplies_p_and_q_separately():
    loads = _random_loads()[0]
    v = _voltages()
    scaled = loads.scaled(1.1, 0.8)
    before, after = loads.powers(v), scaled.powers(v)
    np.testing.assert_allclose(after.real, 1.1 * before.real, rtol=1e-13)
    np.testing.assert_allclose(after.imag, 0.8 * before.imag, rtol=1e-13)
