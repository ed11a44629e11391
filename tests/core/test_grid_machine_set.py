"""FluxMachineSet (tcscframe.grid.components.machine_set): the machines of a set evaluated as
arrays give what each FluxMachine block gives alone (its stator solved for the currents), at
random points and at rest; its partial derivatives against central differences."""

from dataclasses import replace

import numpy as np
import pytest

from tcscframe.errors import ModelError
from tcscframe.grid.components.machine_set import FluxMachineSet, park

from test_grid_machines import CURRENT, VOLTAGE, models

SLOTS = ("Eq_t", "psi_1d", "Ed_t", "psi_2q", "psi_kd", "Ed_s", "psi_kq")


def mixed_blocks(swing="torque"):
    """Every library model, saturated and not, in one swing form (a set takes one)."""
    return [replace(block, name=name, swing=swing) for name, block in models().items()]


def own(block):
    """The slots of ``block``'s flux states, in its order."""
    return [SLOTS.index(name) for name in block.flux_states]


def _block_point(block, s_own, rng):
    x = np.concatenate([[rng.uniform(-1, 1), 1.0 + rng.uniform(-0.02, 0.02)], s_own])
    u = np.array([*rng.uniform(-1.1, 1.1, 2), rng.uniform(1, 3), rng.uniform(0.2, 0.8)])
    return x, u


def test_set_equations_are_each_blocks_equations():
    blocks = mixed_blocks()
    ms = FluxMachineSet.from_machines(blocks, SLOTS)
    rng = np.random.default_rng(5)
    for _ in range(4):
        s = np.where(ms.present, rng.uniform(0.3, 1.3, ms.present.shape), 0.0)
        points = [_block_point(b, s[j, own(b)], rng) for j, b in enumerate(blocks)]
        delta = np.array([x[0] for x, _ in points])
        omega = np.array([x[1] for x, _ in points])
        voltage = np.array([u[0] + 1j * u[1] for _, u in points])
        efd, pm = np.array([u[2] for _, u in points]), np.array([u[3] for _, u in points])
        # the currents each block's stator gives, on the machine base in Park's frame
        current = np.array([complex(*b.h(x, u)[:2]) for b, (x, u) in zip(blocks, points)])
        i_d, i_q = park(delta, current / ms.scale)
        v_d, v_q = park(delta, voltage)
        ed, eq = ms.emf(s, efd)
        r_d, r_q = ms.stator_residuals(ed, eq, i_d, i_q, v_d, v_q)
        assert np.max(np.abs(r_d)) < 1e-12 and np.max(np.abs(r_q)) < 1e-12
        te = ms.torque(ed, eq, i_d, i_q)
        rates = ms.flux_rates(s, i_d, i_q, efd)
        swing = ms.swing_rate(omega, pm, te)
        field = ms.field_current(s, i_d, i_q, efd)
        for j, (b, (x, u)) in enumerate(zip(blocks, points)):
            f, h = b.f(x, u), b.h(x, u)
            assert te[j] == pytest.approx(h[4], rel=1e-12, abs=1e-12)
            assert swing[j] == pytest.approx(f[1], rel=1e-12, abs=1e-12)
            assert rates[j, own(b)] == pytest.approx(f[2:], rel=1e-12, abs=1e-12)
            assert np.all(rates[j, ~ms.present[j]] == 0)
            assert field[j] == pytest.approx(h[7], rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("swing", ["power", "torque", "classical", "mechanical_power"])
def test_swing_and_torque_partials_are_the_derivatives(swing):
    ms = FluxMachineSet.from_machines(mixed_blocks(swing), SLOTS)
    rng = np.random.default_rng(9)
    n = ms.size
    omega, pm, te = 1 + rng.uniform(-0.05, 0.05, n), rng.uniform(0.2, 1, n), rng.uniform(0, 1, n)
    step = 1e-6
    analytic = ms.swing_partials(omega, pm, te)
    numeric = [(ms.swing_rate(omega + step, pm, te) - ms.swing_rate(omega - step, pm, te)),
               (ms.swing_rate(omega, pm, te + step) - ms.swing_rate(omega, pm, te - step)),
               (ms.swing_rate(omega, pm + step, te) - ms.swing_rate(omega, pm - step, te))]
    for a, d in zip(analytic, numeric):
        assert np.broadcast_to(a, (n,)) == pytest.approx(d / (2 * step), rel=1e-7, abs=1e-9)
    values = rng.uniform(-1, 1, (4, n))
    for k, a in enumerate(ms.torque_partials(*values)):
        up, down = values.copy(), values.copy()
        up[k] += step
        down[k] -= step
        assert a == pytest.approx((ms.torque(*up) - ms.torque(*down)) / (2 * step), rel=1e-7,
                                  abs=1e-9)


def test_rest_state_is_each_blocks_rest_state():
    blocks = mixed_blocks()
    ms = FluxMachineSet.from_machines(blocks, SLOTS)
    n = ms.size
    voltage = np.full(n, VOLTAGE)
    current = np.full(n, CURRENT) / ms.scale          # machine base
    rest = ms.initialise(voltage, current)
    for j, block in enumerate(blocks):
        x, ports = block.initialise({"V_re": VOLTAGE.real, "V_im": VOLTAGE.imag,
                                     "I_re": CURRENT.real, "I_im": CURRENT.imag})
        assert rest.delta[j] == pytest.approx(x[0], abs=1e-10)
        assert rest.s[j, own(block)] == pytest.approx(x[2:], rel=1e-9, abs=1e-10)
        assert rest.efd[j] == pytest.approx(ports["Efd"], rel=1e-9)
        assert rest.torque[j] == pytest.approx(ports["Pm"], rel=1e-9)
        u = np.array([VOLTAGE.real, VOLTAGE.imag, rest.efd[j], rest.torque[j]])
        x_set = np.concatenate([[rest.delta[j], 1.0], rest.s[j, own(block)]])
        assert np.max(np.abs(block.f(x_set, u))) < 1e-10


def test_shared_matrices_emf_slots_and_refusals():
    block = models()["sauer_pai"]
    same = FluxMachineSet.from_machines([block, replace(block, name="G2")])
    assert same.shared_flux_matrices() is not None
    assert same.emf_slots() is None                   # E''_d, E''_q mix psi and E' states
    transform = np.vstack([np.eye(4)[0], np.eye(4)[2], block.aq, block.ad])
    kuiava = block.in_coordinates(("Eq_t", "Ed_t", "Eq_st", "Ed_st"), transform)
    slot_d, slot_q = FluxMachineSet.from_machines([kuiava]).emf_slots()
    assert (slot_d.tolist(), slot_q.tolist()) == ([3], [2])
    mixed = FluxMachineSet.from_machines(mixed_blocks(), SLOTS)
    assert mixed.shared_flux_matrices() is None
    with pytest.raises(ModelError, match="one swing form"):
        FluxMachineSet.from_machines([block, replace(block, swing="torque")])
    with pytest.raises(ModelError, match="not among"):
        FluxMachineSet.from_machines([block], ("Eq_t", "Ed_t"))
    with pytest.raises(ModelError, match="unknown swing form"):
        replace(block, swing="speed")
