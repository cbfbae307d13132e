"""Transition policies by name: the one registry that scenarios, studies, their outputs, the
command line and the studio read.

A transition policy is any object with ``static`` and ``transition_altitude(time_s, state)``
(:class:`airdrop.policy.TransitionPolicy`); the classes live with what they need
(:class:`~airdrop.policy.FixedAltitude`, :class:`~airdrop.onboard.OnboardPolicy`,
:class:`~airdrop.montecarlo.ExpectedValuePolicy`, the learning policy of
:mod:`airdrop.montecarlo.learning`).  This module names them: each :class:`PolicyEntry` says
how a scenario's study builds the policy from a :class:`PolicyContext`, which slices it flies
on, and the label its tables and figures use.

To add a policy: write its class beside the ones it resembles, then add one entry to
:data:`REGISTRY`; the scenario schema (``[montecarlo] policies``), ``airdrop montecarlo
--policy`` and the study's outputs pick it up from here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .errors import InputError
from .montecarlo import ExpectedValuePolicy
from .montecarlo.learning import learning_policy
from .onboard import OnboardPolicy
from .policy import FixedAltitude, FixedHeightAboveGround


@dataclass(frozen=True)
class PolicyContext:
    """What a builder may use: a study's built objects.

    Attributes
    ----------
    scenario : Scenario
        The validated scenario (its ``transition``, ``simulation`` and ``montecarlo`` tables).
    distribution : ImpactDistribution
    wind, vehicle, atmosphere, uncertainty
        The built objects the campaign flies in.
    z_inf_m : float
        Inflation distance of the onboard optimizer [m].
    window : dict
        ``z_min_m``, ``z_max_m``: the transition window [m].
    onboard : dict
        Slices name (``"optimized"``, ``"no_uncertainty"``) -> its OnboardConfig.
    wind_error : WindErrorModel or None
    terrain : TerrainTable or None
        Ground heights above the datum the runs land on (``None``: flat at the datum).
    """

    scenario: object
    distribution: object
    wind: object
    vehicle: object
    atmosphere: object
    uncertainty: object
    z_inf_m: float
    window: dict
    onboard: dict
    wind_error: object = None
    terrain: object = None


@dataclass(frozen=True)
class PolicyEntry:
    """One named policy.

    Attributes
    ----------
    name : str
        The name in scenarios and on the command line.
    label : str
        Its name in tables and figures.
    description : str
        One sentence for the schema and the docs.
    slices : str or None
        Which planned slices it flies (a key of :attr:`PolicyContext.onboard`), or None.
    build : callable
        ``build(context) -> TransitionPolicy``.
    nominal : bool
        Whether the study's outputs fly its nominal drop (with history) for the figures.
    """

    name: str
    label: str
    description: str
    slices: str | None
    build: Callable[[PolicyContext], object]
    nominal: bool = False


def _fixed(ctx: PolicyContext):
    return FixedAltitude(ctx.scenario.transition.altitude_m)


def _fixed_agl(ctx: PolicyContext):
    from .core.terrain import flat_table

    table = ctx.terrain if ctx.terrain is not None else flat_table(0.0)
    return FixedHeightAboveGround(ctx.scenario.transition.altitude_m, table)


def _onboard(key: str):
    def build(ctx: PolicyContext):
        return OnboardPolicy(ctx.onboard[key])
    return build


def _reference(ctx: PolicyContext):
    sc = ctx.scenario
    return ExpectedValuePolicy(
        ctx.distribution, ctx.wind, vehicle=ctx.vehicle, atmosphere=ctx.atmosphere,
        uncertainty=ctx.uncertainty, draws=sc.montecarlo.reference_draws, z_inf_m=ctx.z_inf_m,
        seed=sc.montecarlo.seed, time_step_s=sc.simulation.time_step_s,
        sensor_rate_hz=sc.transition.sensor_rate_hz, **ctx.window)


def _learning(estimate: bool):
    def build(ctx: PolicyContext):
        mc = ctx.scenario.montecarlo
        return learning_policy(ctx.onboard["optimized"], ctx.distribution, ctx.vehicle,
                               ctx.uncertainty, mc.perturb, ctx.wind_error, estimate=estimate,
                               draws=mc.learning_draws, seed=mc.seed,
                               exclusion_penalty=mc.learning_exclusion_penalty)
    return build


#: Every policy a scenario can name, in the order the docs list them.
REGISTRY: dict[str, PolicyEntry] = {e.name: e for e in (
    PolicyEntry("fixed", "fixed z_t", "deploy the main at transition.altitude_m", None, _fixed,
                nominal=True),
    PolicyEntry("fixed_agl", "fixed height above ground", "deploy the main at "
                "transition.altitude_m above the ground under the package (the terrain's; "
                "flat ground: the same as 'fixed')", None, _fixed_agl, nominal=True),
    PolicyEntry("optimized", "optimized", "the onboard optimizer on the planned slices "
                "(thesis Ch. 3)", "optimized", _onboard("optimized"), nominal=True),
    PolicyEntry("reference", "brute-force expected value", "brute-force expected value over "
                "parameter draws at every decision", None, _reference),
    PolicyEntry("no_uncertainty", "optimized, no uncertainty in planning (Case 8)",
                "the optimizer on slices planned without parameter uncertainty (thesis Case 8)",
                "no_uncertainty", _onboard("no_uncertainty"), nominal=True),
    PolicyEntry("learning", "learning", "learns the wind error from the drogue's velocity "
                "(Kalman filter) and decides on its posterior (docs/learning.md)", "optimized",
                _learning(True)),
    PolicyEntry("learning_prior", "learning_prior", "the learning policy's decision with the "
                "estimation off (its prior only)", "optimized", _learning(False)),
)}

#: The names, for the scenario schema.
NAMES = tuple(REGISTRY)


def check_names(field: str, names) -> list[str]:
    """Return ``names`` as a list if they are distinct registered names, else raise."""
    names = list(names)
    bad = [n for n in names if n not in REGISTRY]
    if bad or len(set(names)) != len(names):
        raise InputError(field, names, f"must be distinct names among {', '.join(NAMES)}")
    return names


def label(name: str) -> str:
    """The table and figure label of a policy (its name when it is not registered)."""
    entry = REGISTRY.get(name)
    return entry.label if entry is not None else name


def slices_needed(names) -> set[str]:
    """The planned slices the policies ``names`` fly on."""
    return {REGISTRY[n].slices for n in names if REGISTRY[n].slices is not None}


def build_policies(names, ctx: PolicyContext) -> dict:
    """Build the policies ``names`` (name -> TransitionPolicy, in the given order)."""
    return {n: REGISTRY[n].build(ctx) for n in names}
