"""Ghia, Ghia & Shin (1982), lid-driven cavity benchmark, Re = 100 column (case V7).

U. Ghia, K. N. Ghia and C. T. Shin, "High-Re solutions for incompressible flow using the
Navier-Stokes equations and a multigrid method", J. Comput. Phys. 48 (1982) 387-411.

Values are from Table I (u along the vertical line through the geometric centre, x = 0.5) and
Table II (v along the horizontal line through the geometric centre, y = 0.5) of the paper, Re = 100
column, computed on a 129 x 129 grid. The printed coordinates are the grid nodes
(index - 1)/128 rounded to four decimals; the grid indices are kept in ``U_GRID_INDEX`` and
``V_GRID_INDEX``. Unit square, lid y = 1 moving at u = 1 in +x; velocities are in units of the
lid speed.

The tables here are in ascending coordinate order (the paper lists them from 1 down to 0).
"""

from __future__ import annotations

import numpy as np

__all__ = ["ghia_re100", "U_GRID_INDEX", "V_GRID_INDEX"]

# Table I: grid index (1..129), y, u at x = 0.5, Re = 100.
_TABLE_I = (
    (1, 0.0000, 0.00000),
    (8, 0.0547, -0.03717),
    (9, 0.0625, -0.04192),
    (10, 0.0703, -0.04775),
    (14, 0.1016, -0.06434),
    (23, 0.1719, -0.10150),
    (37, 0.2813, -0.15662),
    (59, 0.4531, -0.21090),
    (65, 0.5000, -0.20581),
    (80, 0.6172, -0.13641),
    (95, 0.7344, 0.00332),
    (110, 0.8516, 0.23151),
    (123, 0.9531, 0.68717),
    (124, 0.9609, 0.73722),
    (125, 0.9688, 0.78871),
    (126, 0.9766, 0.84123),
    (129, 1.0000, 1.00000),
)

# Table II: grid index (1..129), x, v at y = 0.5, Re = 100.
_TABLE_II = (
    (1, 0.0000, 0.00000),
    (9, 0.0625, 0.09233),
    (10, 0.0703, 0.10091),
    (11, 0.0781, 0.10890),
    (13, 0.0938, 0.12317),
    (21, 0.1563, 0.16077),
    (30, 0.2266, 0.17507),
    (31, 0.2344, 0.17527),
    (65, 0.5000, 0.05454),
    (104, 0.8047, -0.24533),
    (111, 0.8594, -0.22445),
    (117, 0.9063, -0.16914),
    (122, 0.9453, -0.10313),
    (123, 0.9531, -0.08864),
    (124, 0.9609, -0.07391),
    (125, 0.9688, -0.05906),
    (129, 1.0000, 0.00000),
)

U_GRID_INDEX = np.array([row[0] for row in _TABLE_I], dtype=int)
V_GRID_INDEX = np.array([row[0] for row in _TABLE_II], dtype=int)


def ghia_re100() -> tuple[np.ndarray, np.ndarray]:
    """Return ``(u_table, v_table)`` for Re = 100 (Ghia et al. 1982, Tables I and II).

    ``u_table`` has shape (17, 2), columns (y, u(x = 0.5, y)); ``v_table`` has shape (17, 2),
    columns (x, v(x, y = 0.5)); both in ascending coordinate order, fresh copies.
    """
    u_table = np.array([(y, u) for _, y, u in _TABLE_I], dtype=float)
    v_table = np.array([(x, v) for _, x, v in _TABLE_II], dtype=float)
    return u_table, v_table
