"""The steady-state equivalent of the main-canopy inflation transient (thesis Chapter 3).

The onboard optimizer reads the slices, which assume steady main descent from the transition
altitude (Eq. 30-31), at the point the package reaches once the main is open.  The thesis shifts
the deployment up by the inflation distance ``z_inf`` (130 m); :func:`inflation_equivalent`
also gives the horizontal part, as seconds of wind drift, so the transient lands where the
steady descent it stands for lands.  It lives in the planner layer because it compares a full
simulated deployment (:mod:`airdrop.simulate`) with a steady descent (:mod:`airdrop.descent`).
"""

from __future__ import annotations

from ..atmosphere import Atmosphere, ThesisAtmosphere
from ..descent import descend_main
from ..errors import InputError, positive
from ..model import DropModel
from ..policy import FixedAltitude
from ..simulate import Release, inflation_distance, simulate
from ..vehicle import Vehicle
from ..wind import ConstantWind


def inflation_equivalent(vehicle: Vehicle | None = None, deploy_altitude_m: float = 750.0, *,
                         atmosphere: Atmosphere | None = None, z_inf_m: float | None = None,
                         time_step_s: float = 0.1) -> tuple[float, float]:
    """The steady-state equivalent of the main-canopy inflation transient: ``(z_inf, t_inf)``.

    The slices assume steady main descent from the transition altitude z_t (Eq. 30-31).  A main
    deployed at ``d`` arrives there at drogue speed and slows over ``z_inf`` metres (the thesis
    uses 130 m), drifting with the wind all the while.  The landing of the transient equals the
    landing of a steady descent that starts ``z_inf`` lower and ``t_inf`` seconds of wind drift
    further on, with

        ``t_inf = T_transient(d) - T_steady(d - z_inf)``

    (both times to the ground, in still air, so the horizontal offset in a wind ``w`` is
    ``w t_inf``: the package moves with the air horizontally under the drogue and the main).

    Parameters
    ----------
    vehicle : Vehicle, optional
    deploy_altitude_m : float
        Deployment altitude of the calibrating drop [m]; the middle of the thesis's window plus
        z_inf by default (``t_inf`` varies by about +-0.15 s over 500-1,100 m).
    atmosphere : Atmosphere, optional
    z_inf_m : float, optional
        The vertical offset; :func:`inflation_distance` (steady within 1 %) by default.
    time_step_s : float

    Returns
    -------
    (float, float)
        ``z_inf`` [m] and ``t_inf`` [s].
    """
    vehicle = vehicle or Vehicle()
    atmosphere = atmosphere or ThesisAtmosphere()
    h_dep = positive("deploy_altitude_m", deploy_altitude_m)
    if z_inf_m is None:
        z_inf_m = inflation_distance(vehicle, h_dep, atmosphere=atmosphere,
                                     time_step_s=time_step_s)
    z_inf = float(z_inf_m)
    if not 0.0 <= z_inf < h_dep:
        raise InputError("z_inf_m", z_inf_m, f"must be >= 0 and below deploy_altitude_m "
                         f"({h_dep:g})")
    r = simulate(Release(0.0, 0.0, h_dep + 1500.0), FixedAltitude(h_dep), ConstantWind(),
                 vehicle, atmosphere=atmosphere, time_step_s=time_step_s)
    imp = r.impacts
    t_transient = float(imp.impact_time_s.values[0] - imp.transition_time_s.values[0])
    start = float(imp.transition_altitude_m.values[0]) - z_inf
    steady = descend_main([0.0], [0.0], start, ConstantWind(), vehicle, atmosphere=atmosphere,
                          step_m=1.0)
    return z_inf, t_transient - float(steady.impact_time_s[0])


def calibrate_inflation(model: DropModel, deploy_altitude_m: float, *,
                        z_inf_m: float | None = None,
                        inflation_time_s: float | None = None) -> DropModel:
    """``model`` with its inflation compensation computed once: ``z_inf_m`` and
    ``inflation_time_s`` from :func:`inflation_equivalent` (a calibrating drop deployed at
    ``deploy_altitude_m`` with the model's vehicle, atmosphere and time step), each unless given.
    """
    z_inf, t_inf = inflation_equivalent(model.vehicle, deploy_altitude_m,
                                        atmosphere=model.atmosphere, z_inf_m=z_inf_m,
                                        time_step_s=model.time_step_s)
    return model.replace(z_inf_m=z_inf,
                         inflation_time_s=t_inf if inflation_time_s is None else inflation_time_s)
