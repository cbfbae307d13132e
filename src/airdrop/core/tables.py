"""Linear look-up in tabulated functions of altitude (air density, apparent mass).

Tables are sampled on a uniform altitude grid starting at ``h0`` with spacing ``1/inv_dh``; look-ups
outside the table extrapolate linearly from the end intervals.
"""

import numba as nb
import numpy as np


@nb.njit(cache=True)
def lerp_uniform(table, h0, inv_dh, h):
    """Linearly interpolate ``table`` (uniform grid from ``h0``) at altitude ``h`` [m]."""
    s = (h - h0) * inv_dh
    n = table.shape[0]
    i = int(np.floor(s))
    if i < 0:
        i = 0
    elif i > n - 2:
        i = n - 2
    f = s - i
    return table[i] + f * (table[i + 1] - table[i])
