"""The offline mission planner (thesis Chapter 3): desired impact distribution -> ground joint
PDF -> samples -> boundary-value problems -> Stochastic Liouville back-propagation -> x-y marginal
slices for every altitude between z_t,min and z_t,max."""

from .bvp import BVPResult, quasi_steady_guess, solve_fast
from .bvp_thesis import solve_mssm, solve_ssm
from .release_point import CARP, LineOfControl, carp, line_of_control, peak_of
from .inflation import calibrate_inflation, inflation_equivalent
from .joint import GroundSamples, discretize
from .pipeline import PlannerSettings, PlanResult, plan
from .slices import Slices, compute_slices, open_slices

__all__ = ["BVPResult", "solve_fast", "solve_ssm", "solve_mssm", "quasi_steady_guess",
           "GroundSamples", "discretize", "Slices", "compute_slices", "open_slices",
           "PlannerSettings", "PlanResult", "plan", "LineOfControl", "line_of_control", "CARP",
           "carp", "peak_of", "inflation_equivalent", "calibrate_inflation"]
