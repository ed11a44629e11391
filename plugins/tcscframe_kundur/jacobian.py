"""Analytic Jacobians of the Kundur plant's f, g, h: the machines' partial derivatives from
the grid library's machine set (:class:`~tcscframe.grid.components.machine_set.
FluxMachineSet`), the network's, TCSC's and washout's derived by hand from
:mod:`tcscframe_kundur.plant`.

Written out rather than obtained by automatic differentiation because the project depends on
numpy/scipy only; the derivation is checked against central differences of f, g, h in
``tests/plugins/test_linearisers.py``. TCSC limits are not differentiated (a linear model is taken
inside the limits).

The network part uses rectangular voltages ``V = e + j f``: for a complex-linear map ``I = Y V``,
``dI/de = Y`` and ``dI/df = j Y``, so the real block is ``[[Re Y, -Im Y], [Im Y, Re Y]]``.
"""

from __future__ import annotations

import numpy as np

from tcscframe.grid.components.machine_set import park

from .plant import OMEGA_S


def _derivative_columns(complex_derivative):
    """(d Re, d Im) of a complex quantity as a real 2-vector."""
    return np.array([complex_derivative.real, complex_derivative.imag])


def _tie_line_partials(plant, voltage, x_tcsc):
    """dPtie/d(Re Vi, Im Vi, Re Vk, Im Vk) and dPtie/dX for the branch through the TCSC."""
    net = plant.network
    vi, vk = voltage[net.tcsc_from], voltage[net.tcsc_to]
    y = net.tcsc_branch_admittance(x_tcsc)
    current = y * (vi - vk)
    w = vi * np.conj(y)
    d_voltage = np.array([current.real + w.real, current.imag + w.imag, -w.real, -w.imag])
    d_x = float((vi * np.conj(1j * y ** 2 * (vi - vk))).real)
    return d_voltage, d_x


def _constant_machine_blocks(plant, blocks):
    """The entries of the machines' rows that depend on the parameters only: angle rates,
    flux and exciter matrices, stator impedances and the E'' coefficients of the stator."""
    p, ms = plant.parameters, plant.machine_set
    fx, fz, gx, gz = blocks["fx"], blocks["fz"], blocks["gx"], blocks["gz"]
    ix = plant.index
    ra, xd2, xq2 = ms.ra.tolist(), ms.xd2.tolist(), ms.xq2.tolist()
    for j in range(len(plant.machines)):
        row_w, i_col, col_d = ix["omega"][j], 2 * j, ix["delta"][j]
        if plant.has_delta[j]:
            fx[col_d, row_w] = OMEGA_S
            if plant.reference_index is not None:
                fx[col_d, ix["omega"][plant.reference_index]] -= OMEGA_S
        rows = [ix[name][j] for name in ms.flux_states]
        (cols_d, vals_d), (cols_q, vals_q) = plant.emf_columns[j]
        for cols, vals, row in ((cols_d, vals_d, i_col), (cols_q, vals_q, i_col + 1)):
            for col, coefficient in zip(cols, vals):
                gx[row, col] = coefficient       # the stator residuals' E'' terms
        fx[np.ix_(rows, rows)] = ms.M[j]
        fz[np.ix_(rows, [i_col, i_col + 1])] = ms.N[j]
        if p.field_voltage == "exciter":
            row_e = ix["Efd"][j]
            fx[rows, row_e] = ms.F[j]
            fx[row_e, row_e] = plant.exciters.a[j]
        gz[i_col, i_col], gz[i_col, i_col + 1] = -ra[j], xq2[j]
        gz[i_col + 1, i_col], gz[i_col + 1, i_col + 1] = -xd2[j], -ra[j]


def _machine_blocks(plant, s, blocks):
    """Swing and exciter rows of every machine, the stator's dependence on the angle and the
    terminal voltage, and each machine's current injection (the entries that depend on the
    point; the constant ones are set by :func:`_constant_machine_blocks`)."""
    p, sp, ms = plant.parameters, plant.setpoints, plant.machine_set
    fx, fz, gx, gz = blocks["fx"], blocks["fz"], blocks["gx"], blocks["gz"]
    ix = plant.index
    ed, eq = ms.emf(s["fluxes"].T, s["Efd"])
    d_ed, d_eq, d_id, d_iq = ms.torque_partials(ed, eq, s["Id"], s["Iq"])
    te = ms.torque(ed, eq, s["Id"], s["Iq"])
    d_omega, d_te, _ = ms.swing_partials(s["omega"], sp.mechanical, te)
    # per machine as Python floats: the loop below sets single entries (numpy's sin and cos
    # give the same bits on an array as on each element; its complex products and abs are
    # vectorised and may not, so those stay per element)
    d_omega = np.broadcast_to(d_omega, te.shape).tolist()
    swing_d, swing_q = (d_te * d_ed).tolist(), (d_te * d_eq).tolist()
    swing_id, swing_iq = (d_te * d_id).tolist(), (d_te * d_iq).tolist()
    scales = ms.scale.tolist()
    sines, cosines = np.sin(s["delta"]).tolist(), np.cos(s["delta"]).tolist()
    voltage = s["V"]
    for j, bus in enumerate(plant.machine_bus.tolist()):
        sin, cos = sines[j], cosines[j]
        row_w, i_col, col_d = ix["omega"][j], 2 * j, ix["delta"][j]
        v_col = plant.bus_column[bus]
        (cols_d, vals_d), (cols_q, vals_q) = plant.emf_columns[j]
        fx[row_w, row_w] = d_omega[j]
        # T_e depends on the states through E''d = a_d . s and E''q = a_q . s
        for cols, vals, slope in ((cols_d, vals_d, swing_d[j]), (cols_q, vals_q, swing_q[j])):
            for col, coefficient in zip(cols, vals):
                fx[row_w, col] += slope * coefficient
        fz[row_w, i_col], fz[row_w, i_col + 1] = swing_id[j], swing_iq[j]
        if p.field_voltage == "exciter" and v_col >= 0:
            row_e = ix["Efd"][j]
            # |Vt| = |V| (element by element: numpy's abs of a complex array is vectorised
            # and may differ in the last bit)
            gain = plant.exciters.b_vt[j] / abs(voltage[bus])
            fz[row_e, v_col] = gain * voltage[bus].real
            fz[row_e, v_col + 1] = gain * voltage[bus].imag
        # stator equations: rows i_col (d axis) and i_col + 1 (q axis) of g
        if plant.has_delta[j]:
            v_d, v_q = park(s["delta"][j], voltage[bus])
            gx[i_col, col_d], gx[i_col + 1, col_d] = -v_q, v_d
        if v_col >= 0:
            scale = scales[j]
            gz[i_col, v_col], gz[i_col, v_col + 1] = -sin, cos
            gz[i_col + 1, v_col], gz[i_col + 1, v_col + 1] = -cos, -sin
            # the machine's current injection into its bus's current balance
            gz[v_col, i_col], gz[v_col, i_col + 1] = scale * sin, scale * cos
            gz[v_col + 1, i_col], gz[v_col + 1, i_col + 1] = -scale * cos, scale * sin
            if plant.has_delta[j]:
                i_d, i_q = s["Id"][j], s["Iq"][j]
                gx[v_col, col_d] = scale * (i_d * cos - i_q * sin)
                gx[v_col + 1, col_d] = scale * (i_d * sin + i_q * cos)


def _fixed_network_block(plant):
    """``d(-Y_fixed V)/d(Re V, Im V)`` on the free buses (the columns after the machine
    currents, which hold the free buses' voltages in bus order), built once per plant."""
    if plant._fixed_network_gz is None:
        free, cols = plant.free_buses, plant.bus_column[plant.free_buses]
        first = 2 * len(plant.machines)
        assert np.array_equal(cols, first + 2 * np.arange(free.size))
        y_free = np.asarray(plant.network.y_fixed_dense, complex)[np.ix_(free, free)]
        block = np.empty((2 * free.size, 2 * free.size))
        block[0::2, 0::2], block[0::2, 1::2] = -y_free.real, y_free.imag
        block[1::2, 0::2], block[1::2, 1::2] = -y_free.imag, -y_free.real
        plant._fixed_network_gz = block
    return plant._fixed_network_gz


def _network_blocks(plant, s, blocks):
    """-Y V and the loads on the free buses' current balances; the TCSC's effect on them."""
    gx, gz = blocks["gx"], blocks["gz"]
    voltage, x_tcsc, net = s["V"], s["X_eff"], plant.network
    # -Y V: the fixed network's block is constant, the TCSC branch's stamps are added
    # (-(Yf + y) = -Yf - y exactly in floating point, so this is the full matrix's block)
    first = 2 * len(plant.machines)
    gz[first:, first:] = _fixed_network_block(plant)
    y = net.tcsc_branch_admittance(x_tcsc)
    for a, b, sign in ((net.tcsc_from, net.tcsc_from, 1.0), (net.tcsc_to, net.tcsc_to, 1.0),
                       (net.tcsc_from, net.tcsc_to, -1.0), (net.tcsc_to, net.tcsc_from, -1.0)):
        row, column = plant.bus_column[a], plant.bus_column[b]
        if row >= 0 and column >= 0:
            stamp = sign * y
            gz[row, column] -= stamp.real
            gz[row, column + 1] += stamp.imag
            gz[row + 1, column] -= stamp.imag
            gz[row + 1, column + 1] -= stamp.real
    for bus, block in zip(plant.load_bus,
                          plant.loads.real_jacobian(voltage[plant.load_bus])):
        c = plant.bus_column[bus]
        gz[c:c + 2, c:c + 2] -= block
    y = net.tcsc_branch_admittance(x_tcsc)
    d_branch = 1j * y ** 2 * (voltage[net.tcsc_from] - voltage[net.tcsc_to])
    for bus, sign in ((net.tcsc_from, 1.0), (net.tcsc_to, -1.0)):
        c = plant.bus_column[bus]
        if c >= 0:
            gx[c:c + 2, plant.ix_tcsc] -= sign * _derivative_columns(d_branch)


def _tcsc_and_output_blocks(plant, s, blocks):
    """TCSC lag, washout and the outputs (all functions of Ptie)."""
    p, net = plant.parameters, plant.network
    fx, fz, fu = blocks["fx"], blocks["fz"], blocks["fu"]
    fx[plant.ix_tcsc, plant.ix_tcsc] = -1.0 / p.tcsc_time_constant
    fu[plant.ix_tcsc, :] = 1.0 / p.tcsc_time_constant  # Xref and Xsup both enter the sum
    d_tie_v, d_tie_x = _tie_line_partials(plant, s["V"], s["X_eff"])
    tie_z = np.zeros(len(plant.algebraic_names))
    for bus, values in ((net.tcsc_from, d_tie_v[:2]), (net.tcsc_to, d_tie_v[2:])):
        c = plant.bus_column[bus]
        if c >= 0:
            tie_z[c:c + 2] += values
    tie_x = np.zeros(len(plant.state_names))
    tie_x[plant.ix_tcsc] = d_tie_x
    if plant.ix_washout is not None:
        tw = p.washout_time_constant
        fx[plant.ix_washout] += tie_x / tw
        fx[plant.ix_washout, plant.ix_washout] -= 1.0 / tw
        fz[plant.ix_washout] = tie_z / tw
    for r, name in enumerate(plant.output_names):
        blocks["hx"][r], blocks["hz"][r] = tie_x, tie_z
        if name == "Ptie_washout":
            blocks["hx"][r, plant.ix_washout] -= 1.0


def analytic_jacobians(plant, x, z, u) -> dict:
    """``{"fx", "fz", "fu", "gx", "gz", "gu", "hx", "hz", "hu"}`` of a bound plant at (x, z, u)."""
    sizes = {"f": len(plant.state_names), "g": len(plant.algebraic_names),
             "h": len(plant.output_names), "x": len(plant.state_names),
             "z": len(plant.algebraic_names), "u": len(plant.input_names)}
    if plant._constant_jacobians is None:
        constant = {a + b: np.zeros((sizes[a], sizes[b])) for a in "fgh" for b in "xzu"}
        _constant_machine_blocks(plant, constant)
        plant._constant_jacobians = constant
    blocks = {key: block.copy() for key, block in plant._constant_jacobians.items()}
    s = plant.unpack(x, z, u)
    _machine_blocks(plant, s, blocks)
    _network_blocks(plant, s, blocks)
    _tcsc_and_output_blocks(plant, s, blocks)
    return blocks
