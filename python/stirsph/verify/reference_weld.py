"""The independent mesh-based solution of the paper weld (``cases/paper-validation.toml``).

Computed for this project (issue #18) with the pin a hole in a mesh remeshed at every step (body
fitted, the rigid tool velocity on its circle); a second solution, the pin penalised (Brinkman)
on a fixed mesh, agrees with it to 0.13% / 0.15% RMS of the temperature rise along A-A / B-B at
9 s and to 0.06% in heat. The numbers are those the issue prints. The reference's own energy
ledger closes to about 0.6%: its stored heat at 9 s is 920.5 kJ/m against 935.6 kJ/m generated
and about 9.5 kJ/m lost through the edges (bench/RESULTS.md, issue #18 item 7).
"""

from __future__ import annotations

#: Initial plate temperature of the case (C): the rise is T - T0.
T0_C = 25.0
#: Heat generated up to t (s): J/m.
HEAT_J_PER_M = {0.2: 111600.0, 1.0: 301100.0, 2.0: 432500.0, 4.0: 613900.0, 9.0: 935600.0}
#: T at 9 s along A-A (y = 10 mm): x (m) -> T (C).
LINE_AA_C = {0.0: 472.1, 0.02: 489.6, 0.03: 440.1, 0.04: 312.2, 0.05: 274.2}
#: T at 9 s along B-B (x = 25 mm): y (m) -> T (C).
LINE_BB_C = {0.0: 452.0, 0.005: 472.4, 0.015: 471.4, 0.02: 450.6}
#: Means over the window [8.5, 9] s: heat rate (W/m) and torque (N m/m; the reference gives
#: 2850-2871 from its traction and its dissipation, the middle is used).
WINDOW_S = (8.5, 9.0)
HEAT_W_PER_M = 52100.0
TORQUE_N_M_PER_M = 2860.0
