"""The per-drop bounds of :mod:`airdrop.montecarlo.bounds` for a finished study: its
campaign's draws flown again at every deployment altitude of the window (fixed triggers: the
same release points, parameters and truth wind profiles), then both bounds."""

from __future__ import annotations

import numpy as np

from ..montecarlo import bounds as mb
from ..policy import FixedAltitude
from ..study import fly_on_study_draws


def fly_window(study, step_m: float = mb.GRID_STEP_M, workers=None):
    """Fly the study's campaign draws with a fixed deployment at every altitude of the window.

    Returns ``(h, deployed, xy, cd)``: the trigger altitudes ``(K,)`` [m], the actual
    deployment altitudes ``(n, K)`` [m], the impacts ``(n, K, 2)`` [m] and the drops' main
    C_d ``(n,)``.
    """
    ps = study.scenario.planner
    h = mb.deployment_grid(ps.z_min_m + study.z_inf_m, ps.z_max_m + study.z_inf_m, step_m)
    camp = fly_on_study_draws(study, {f"h{k}": FixedAltitude(float(v)) for k, v in enumerate(h)},
                              workers=workers)
    imp = [camp.impacts[f"h{k}"] for k in range(h.size)]
    dep = np.column_stack([i.transition_altitude_m.values for i in imp])
    xy = np.stack([np.column_stack([i.impact_x_m.values, i.impact_y_m.values]) for i in imp],
                  axis=1)
    return h, dep, xy, np.asarray(camp.parameters.main_drag_coefficient, float)


def unseen_drift(study, deployed, cd):
    """:func:`airdrop.montecarlo.bounds.unseen_drift` for the study's error and drop model."""
    sc = study.scenario
    return mb.unseen_drift(sc.montecarlo.wind_error.build(), float(sc.release.altitude_m),
                           sc.montecarlo.seed, deployed, cd, vehicle=study.vehicle,
                           atmosphere=study.atmosphere, z_inf_m=study.z_inf_m,
                           inflation_time_s=study.inflation_time_s)


def bounds(study, *, exclusion=None, reference_cep50_m=None, cut=None,
           step_m: float = mb.GRID_STEP_M, workers=None) -> dict:
    """:func:`airdrop.montecarlo.bounds.per_drop_bounds` of a study flown under the correlated
    error (``exclusion``, ``reference_cep50_m`` and ``cut`` as there)."""
    h, dep, xy, cd = fly_window(study, step_m, workers)
    D, s = unseen_drift(study, dep, cd)
    return mb.per_drop_bounds(h, xy, study.target_xy_m, D, s, step_m=step_m, exclusion=exclusion,
                              reference_cep50_m=reference_cep50_m, cut=cut)
