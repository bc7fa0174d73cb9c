"""Martin & Moyce (1952): surge front of a collapsing liquid column, the dam-break reference.

Source: J. C. Martin and W. J. Moyce, "Part IV. An experimental study of the collapse of liquid
columns on a rigid horizontal plane", Phil. Trans. R. Soc. Lond. A 244 (882), 312-324 (1952),
doi:10.1098/rsta.1952.0006, Figure 3: front position for a column of width a and height n*a
with n^2 = 2, in their non-dimensional variables Z = x/a against T = t*sqrt(2 g / a).

The numbers below are the digitisation of that figure published with PySPH
(pypr/pysph, pysph/examples/db_exp_data.py, series `mm_data_1` for a = 1.125 in and
`mm_data_2` for a = 2.25 in; read at commit 483e4449f50719350fc2857e8163ea3aae637cc7). They are
re-typed here, not re-digitised: values are as precise as that digitisation (about +-0.05 in
both T and Z judging by the scatter between the two column sizes), no better.

Gate: the experiment released the column by removing a membrane/gate, which takes a finite time;
the simulation has no gate (all particles are free at t = 0). The benchmark therefore reports the
error both as measured (no shift) and after the best constant delay Delta T >= 0 applied to the
simulation (see precision.front_errors), so the gate's effect is visible, not hidden.
"""
from __future__ import annotations

import numpy as np

REFERENCE = ("Martin & Moyce (1952), Phil. Trans. R. Soc. A 244, Fig. 3, n^2 = 2; digitised "
             "values from PySPH pysph/examples/db_exp_data.py (mm_data_1: a = 1.125 in, "
             "mm_data_2: a = 2.25 in)")

# (T, Z) pairs; T = t sqrt(2g/a), Z = x/a (front distance from the back wall over column width).
COLUMN_1125_IN = np.array([
    (0.849, 1.245), (1.212, 1.443), (1.602, 1.884), (2.283, 2.689), (2.950, 3.728),
    (3.598, 4.528), (3.905, 4.999), (4.592, 5.841), (4.961, 6.271), (5.316, 6.717)])
COLUMN_225_IN = np.array([
    (0.832, 1.217), (1.219, 1.474), (1.997, 2.292), (2.547, 2.995), (3.345, 4.134),
    (4.034, 4.944), (4.418, 5.881), (5.091, 6.980), (5.685, 7.945), (6.306, 8.966),
    (6.822, 9.986), (7.439, 10.963), (8.031, 11.977), (8.633, 13.005), (9.237, 13.970)])

T_WINDOW = (0.4, 2.5)   # the comparison window of the benchmark


def surge_front(t_min: float = T_WINDOW[0], t_max: float = T_WINDOW[1]) -> np.ndarray:
    """Both column sizes pooled, sorted by T, with t_min <= T <= t_max: (k, 2) of (T, Z)."""
    data = np.vstack([COLUMN_1125_IN, COLUMN_225_IN])
    data = data[np.argsort(data[:, 0])]
    keep = (data[:, 0] >= t_min) & (data[:, 0] <= t_max)
    return data[keep]


def time_scale(a: float, g: float) -> float:
    """sqrt(2g/a): multiply simulated seconds by this to get Martin & Moyce's T."""
    return float(np.sqrt(2.0 * g / a))
