"""Onboard transition-altitude optimization (thesis Chapter 3, "Transition Altitude Optimization").

The flight-computer side of the method: the planner's x-y marginal slices are stored on the
package; at each sensor update the drogue descent is predicted from the measured state, the
slice density along the prediction phi_d(z) is evaluated (Fig. 3.8) and z_t* is chosen by arg max
(Eq. 35) or by sampling (Eq. 36); the main is deployed at z_t* + z_inf.

This package imports only numpy and the standard library, and none of the rest of ``airdrop``
(its modules import each other relatively), so the folder can be copied to a flight computer and
imported as a top-level package.

Contents: :class:`SliceTable` (slices as arrays, ``.npz`` storage, ``density_along``),
:class:`WindColumn`, :class:`GroundTable` (terrain under the package), :class:`DrogueParams`, the predictors :func:`predict_quasi_steady` (onboard)
and :func:`predict_numerical` (RK4 reference), :class:`OnboardConfig`, :class:`OnboardOptimizer`
(one package, :class:`Decision` per update, its :class:`Status`) and :class:`OnboardPolicy` (the
optimizer as a transition policy of :func:`airdrop.simulate`, vectorized over drops).
"""

from .config import OnboardConfig
from .decision import Decision
from .numerical import predict_numerical
from .optimizer import OnboardOptimizer
from .physics import DrogueParams, air_density
from .policy import OnboardPolicy
from .quasi_steady import DriftTable, Track, predict_quasi_steady
from .status import STATUS_TEXT, Status
from .table import SliceTable
from .terrain import GroundTable
from .wind import WindColumn

__all__ = ["OnboardConfig", "Decision", "STATUS_TEXT", "Status", "predict_numerical",
           "OnboardOptimizer", "DrogueParams", "air_density", "OnboardPolicy", "DriftTable",
           "Track", "predict_quasi_steady", "SliceTable", "WindColumn", "GroundTable"]
