"""Canopy inflation model, thesis Eq. (13)-(15).

Notes
-----
The thesis gives the radius rate (Eq. 13)

    dR/dt = 6 R0 (1 - eta) / t0^6 [(1 - eta) t^5 + eta t0^3 t^2]

and the area law (Eq. 15), which rearranged reads ``sqrt(S/S0) = R/R0 = eta + (1 - eta)(t/t0)^3``.
They disagree: Eq. (13) is the derivative of ``R = R0 [eta + (1 - eta)(t/t0)^3]^2`` (it starts at
``eta^2 R0``), while Eq. (15) makes the radius itself ``R0 [eta + (1 - eta)(t/t0)^3]`` (starting at
``eta R0``).  Both reach ``R0`` at ``t0``.  Both are available through the exponent ``power``
(``R = R0 base^power``): ``power = 1`` is Eq. (15), the default, because it keeps the line-stretch
radius ``eta R0`` that the definition of eta describes; ``power = 2`` is Eq. (13).
"""

import numba as nb


@nb.njit(cache=True)
def opening_time(r0, porosity, snatch_speed):
    """Canopy opening time ``t0 = 0.339 / (0.121 - C_eff) * 2 R0 / V_S`` [s], Eq. (14)."""
    return 0.339 / (0.121 - porosity) * 2.0 * r0 / snatch_speed


@nb.njit(cache=True)
def radius_and_rate(tau, r0, eta, t0, power):
    """Canopy radius [m] and its rate [m s-1] at ``tau`` (0 <= tau <= t0) seconds after line
    stretch; after ``t0`` the canopy is the fully inflated main phase, where R = R0."""
    # Only called during inflation (tau <= t0).  The last RK4 stage of the sub-step that ends
    # inflation sits at tau = t0 (up to rounding), where the law's left limit applies: R = R0
    # with the rate still 3 R0 (1 - eta) / t0, not 0.  Clamp rather than switch the rate off.
    if tau > t0:
        tau = t0
    elif tau < 0.0:
        tau = 0.0
    s = tau / t0
    base = eta + (1.0 - eta) * s * s * s
    dbase = 3.0 * (1.0 - eta) * s * s / t0
    if power == 1.0:
        return r0 * base, r0 * dbase
    return r0 * base ** power, power * r0 * base ** (power - 1.0) * dbase
