"""Kalker coefficients: table nodes exact, monotone between nodes, Poisson interpolation."""

from __future__ import annotations

import numpy as np
import pytest

from railcosim.fmus.wheelrail.kalker import (
    G_NODES,
    NU_NODES,
    TABLES,
    kalker_coefficients,
)


@pytest.mark.parametrize("j", range(3))
def test_every_node_is_returned_exactly(j):
    nu = NU_NODES[j]
    for case, tabs in TABLES.items():
        q = G_NODES if case == "a_le_b" else 1.0 / G_NODES
        got = kalker_coefficients(q, nu)
        for k in range(4):
            np.testing.assert_allclose(got[k], tabs[k][:, j], rtol=1e-12, atol=0)


def test_monotone_between_nodes():
    for case, tabs in TABLES.items():
        for k in range(4):
            for j, nu in enumerate(NU_NODES):
                col = tabs[k][:, j]
                for i in range(len(G_NODES) - 1):
                    g = np.linspace(G_NODES[i], G_NODES[i + 1], 41)
                    q = g if case == "a_le_b" else 1.0 / g
                    v = kalker_coefficients(q, nu)[k]
                    step = np.sign(col[i + 1] - col[i])
                    d = np.diff(v) * step
                    assert np.all(d >= -1e-12), (case, k, nu, i)
                    assert min(col[i], col[i + 1]) - 1e-12 <= v.min()
                    assert v.max() <= max(col[i], col[i + 1]) + 1e-12


def test_poisson_interpolation_is_linear_between_columns():
    q = np.array([0.3, 1.0, 4.0])
    lo = kalker_coefficients(q, 0.25)
    hi = kalker_coefficients(q, 0.5)
    mid = kalker_coefficients(q, 0.28)
    for k in range(4):
        np.testing.assert_allclose(mid[k], lo[k] + 0.12 * (hi[k] - lo[k]), rtol=1e-12)


def test_clipping_is_flagged_and_bad_poisson_rejected():
    c = kalker_coefficients(np.array([0.05, 20.0]), 0.28)
    assert c[4].tolist() == [True, True]
    np.testing.assert_allclose(c[0], kalker_coefficients(np.array([0.1, 10.0]), 0.28)[0])
    with pytest.raises(ValueError, match="poisson = 0.6"):
        kalker_coefficients(np.array([1.0]), 0.6)
