"""The thesis's defaults have one home (airdrop.defaults); the numbers are those of the thesis,
and the copies that airdrop.onboard must keep (it imports nothing of the package) stay equal.

Sources: thesis Appendix B, Table B1 (package, canopies, uncertainty, z window); Chapter 3
("a value of z_inf = 130 m was determined via simulation"); Eq. (21) constants as in the
thesis's C++ listing (Appendix A).  Equalities are exact: these are typed-in constants, so any
difference is a copy that drifted.
"""

import dataclasses

import airdrop
from airdrop import atmosphere, defaults
from airdrop.core import dynamics
from airdrop.onboard import learning as onboard_learning
from airdrop.onboard import physics as onboard_physics
from airdrop.onboard.config import OnboardConfig
from airdrop.planner import PlannerSettings
from airdrop.onboard import config as onboard_config
from airdrop.scenario import PlannerSpec, TransitionSpec, UncertaintySpec, VehicleSpec


def test_values_are_table_b1():
    """Thesis Appendix B, Table B1, row by row."""
    assert defaults.PACKAGE_MASS_KG == 1048.0               # m: 1,048 kg
    assert defaults.MAIN_DRAG_COEFFICIENT == 1.0487         # C_d-bar
    assert defaults.MAIN_RADIUS_M == 9.75                   # R
    assert defaults.DROGUE_DRAG_COEFFICIENT == 0.6          # C_d,dr
    assert defaults.DROGUE_RADIUS_M == 2.3                  # R_dr
    assert defaults.APPARENT_MASS_COEFFICIENT == 0.25       # k_a
    assert defaults.SIGMA_MAIN_CD == 0.0422                 # sigma_c
    assert defaults.SIGMA_WIND_SCALE == 0.05                # sigma_w
    assert defaults.SIGMA_WIND_DIRECTION_RAD == 0.0873      # sigma_psi [rad]
    assert defaults.Z_T_MIN_M == 240.0                      # z_t,min
    assert defaults.Z_T_MAX_M == 1000.0                     # z_t,max
    assert defaults.THESIS_Z_INF_M == 130.0                 # Chapter 3
    assert defaults.FIXED_TRANSITION_ALTITUDE_M == 625.0    # Fig. 5.5, Case 5, road case


def test_library_defaults_read_the_home():
    v = airdrop.Vehicle()
    assert (v.mass_kg, v.main.drag_coefficient, v.main.radius_m, v.drogue.drag_coefficient,
            v.drogue.radius_m, v.main.apparent_mass_coefficient,
            v.drogue.apparent_mass_coefficient) == (
        defaults.PACKAGE_MASS_KG, defaults.MAIN_DRAG_COEFFICIENT, defaults.MAIN_RADIUS_M,
        defaults.DROGUE_DRAG_COEFFICIENT, defaults.DROGUE_RADIUS_M,
        defaults.APPARENT_MASS_COEFFICIENT, defaults.APPARENT_MASS_COEFFICIENT)
    u = airdrop.Uncertainty()
    assert u.main_drag_coefficient.params == {"loc": defaults.MAIN_DRAG_COEFFICIENT,
                                              "scale": defaults.SIGMA_MAIN_CD}
    assert u.wind_magnitude_scale.params["scale"] == defaults.SIGMA_WIND_SCALE
    assert u.wind_direction_offset_rad.params["scale"] == defaults.SIGMA_WIND_DIRECTION_RAD
    # the schema builds the same objects as the library's defaults
    assert VehicleSpec().build() == v
    su = UncertaintySpec().build(defaults.MAIN_DRAG_COEFFICIENT)
    assert su.main_drag_coefficient.params == u.main_drag_coefficient.params
    assert su.wind_magnitude_scale.params == u.wind_magnitude_scale.params
    assert su.wind_direction_offset_rad.params == u.wind_direction_offset_rad.params
    window = (defaults.Z_T_MIN_M, defaults.Z_T_MAX_M)
    assert (PlannerSpec().z_min_m, PlannerSpec().z_max_m) == window
    assert (PlannerSettings().z_min_m, PlannerSettings().z_max_m) == window
    assert TransitionSpec().altitude_m == defaults.FIXED_TRANSITION_ALTITUDE_M


def test_onboard_copies_equal_the_home():
    """airdrop.onboard imports nothing of the package (its import-linter contract), so it keeps
    its own copies; they must not drift from airdrop.defaults and airdrop.atmosphere."""
    d = onboard_physics.DrogueParams()
    assert (d.mass_kg, d.drag_coefficient, d.radius_m, d.apparent_mass_coefficient) == (
        defaults.PACKAGE_MASS_KG, defaults.DROGUE_DRAG_COEFFICIENT, defaults.DROGUE_RADIUS_M,
        defaults.APPARENT_MASS_COEFFICIENT)
    assert d == onboard_physics.DrogueParams.from_vehicle(airdrop.Vehicle())
    # Eq. (21) and g, as the library's atmosphere and kernels use them
    assert onboard_physics.RHO0_KG_M3 == atmosphere.RHO0_KG_M3
    assert onboard_physics.LAPSE_PER_M == atmosphere.LAPSE_PER_M
    assert onboard_physics.EXPONENT == atmosphere.EXPONENT
    assert onboard_physics.G0 == dynamics.G0
    fields = {f.name: f for f in dataclasses.fields(OnboardConfig)}
    assert fields["z_inf_m"].default == defaults.THESIS_Z_INF_M
    assert onboard_config.DEFAULT_ALTITUDE_M == defaults.FIXED_TRANSITION_ALTITUDE_M
    learning = {f.name: f for f in dataclasses.fields(onboard_learning.LearningConfig)}
    main = learning["main"].default_factory()
    assert (main.mass_kg, main.drag_coefficient, main.radius_m) == (
        defaults.PACKAGE_MASS_KG, defaults.MAIN_DRAG_COEFFICIENT, defaults.MAIN_RADIUS_M)
    assert learning["sigma_main_cd"].default == defaults.SIGMA_MAIN_CD


def test_onboard_density_equals_the_library_atmosphere():
    """The onboard copy of Eq. (21) evaluates to the library's (not only the same constants)."""
    import numpy as np
    h = np.linspace(0.0, 9000.0, 31)
    np.testing.assert_array_equal(onboard_physics.air_density(h, 120.0),
                                  atmosphere.ThesisAtmosphere(120.0).density(h))
