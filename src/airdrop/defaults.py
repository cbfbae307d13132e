"""The thesis's default numbers, in one place: Appendix B (Table B1) and z_inf (Chapter 3).

Every default of the library (the :class:`~airdrop.vehicle.Vehicle` and
:class:`~airdrop.uncertainty.Uncertainty` defaults, the scenario schema's field defaults, the
planner's and the reference policy's transition window, the study's calibration drop) reads
these names; nothing retypes the numbers.  The exception is :mod:`airdrop.onboard`, which
imports nothing of the package (it runs alone on the flight computer): its copies
(``DrogueParams``, ``OnboardConfig``, the learning policy's main canopy) are pinned equal to
these by ``tests/unit/test_defaults.py``, as are the thesis values themselves.

This module imports nothing: it is the bottom layer.
"""

#: Package mass m [kg] (Table B1).
PACKAGE_MASS_KG = 1048.0
#: Main-parachute nominal drag coefficient C_d-bar, on ``S = pi R^2`` [-] (Table B1).
MAIN_DRAG_COEFFICIENT = 1.0487
#: Main-parachute radius R [m] (Table B1; G-12E).
MAIN_RADIUS_M = 9.75
#: Drogue drag coefficient C_d,dr [-] (Table B1).
DROGUE_DRAG_COEFFICIENT = 0.6
#: Drogue radius R_dr [m] (Table B1; a 4.57 m diameter ring-slot drogue).
DROGUE_RADIUS_M = 2.3
#: Apparent-mass coefficient k_a of Eq. (4), both canopies [-] (Table B1).
APPARENT_MASS_COEFFICIENT = 0.25

#: Standard deviation sigma_c of the main drag coefficient, Eq. (26) [-] (Table B1).
SIGMA_MAIN_CD = 0.0422
#: Standard deviation sigma_w of the wind-magnitude scale [-] (Table B1).
SIGMA_WIND_SCALE = 0.05
#: Standard deviation sigma_psi of the wind-direction offset [rad] (Table B1).
SIGMA_WIND_DIRECTION_RAD = 0.0873

#: Minimum allowable transition altitude z_t,min [m above ground] (Table B1).
Z_T_MIN_M = 240.0
#: Maximum allowable transition altitude z_t,max [m above ground] (Table B1).
Z_T_MAX_M = 1000.0

#: The thesis's inflation distance z_inf [m] (Chapter 3, "Transition altitude optimization":
#: "a value of z_inf = 130 m was determined via simulation").  The library computes its own
#: (:func:`airdrop.simulate.inflation_distance`, about 128 m for the Appendix B package); this
#: value is the onboard default and the thesis's nominal offset between a transition altitude
#: and its deployment altitude, e.g. for placing a calibration drop in the middle of the
#: window (:func:`airdrop.study.run_study`).
THESIS_Z_INF_M = 130.0

#: The thesis's fixed-altitude baseline: the main deployed at z_t = 625 m above ground, the
#: policy the optimized one is compared with in Fig. 5.5, Case 5 and the road case (Chapter 5).
#: The scenario's ``[transition] altitude_m`` default and the onboard fallback altitude.
FIXED_TRANSITION_ALTITUDE_M = 625.0
