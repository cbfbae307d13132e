"""The words of the reproduction's checks: what each result means when a check fails.

Templates for ``str.format``, filled by :mod:`.checks` with the run's numbers (field names in
braces; ``{x:+.1f}`` as in Python).  The physics is explained here, once, not in the code that
decides which sentence applies.
"""

# -- Fig. 5.5 (part 3) ----------------------------------------------------------------------------
REFERENCE_GAP = ("the slices-based optimizer lands farther from the target than the brute-force "
                 "policy on the same draws; see the nominal-drop diagnostic below")
OPTIMIZED_CEP = "see the along-wind bias and the nominal-drop diagnostic"
NOT_INFLATION = (
    "not an inflation bias: on slices planned without uncertainty, unperturbed drops from "
    "three release points deploy {gap0_lo:+.1f} to {gap0_hi:+.1f} m from the altitude at "
    "which the nominal line of control hits the target and land {miss0_lo:+.1f} to "
    "{miss0_hi:+.1f} m along the wind, so the predictor and the inflation compensation are "
    "unbiased; on the thesis's slices (all three uncertainties planned) they deploy "
    "{gap_lo:+.0f} to {gap_hi:+.0f} m low: the shift is the optimum of the expected inverse "
    "cost under the planned uncertainty")
NO_UNCERTAINTY_RUN = ("; the optimizer on the slices planned without uncertainty flies the "
                      "same {runs} draws to a mean along-wind error of {error:+.1f} m (CEP50 "
                      "{cep50:.1f} m)")
DECISION_BIAS = (
    "unperturbed drops miss too: from three release points the optimizer deployed the main "
    "{gap_lo:+.0f} to {gap_hi:+.0f} m from the altitude at which the nominal line of control "
    "hits the target, missing by {miss_lo:+.0f} to {miss_hi:+.0f} m along the wind (so the "
    "bias is in the decision: the z_t* it picks and its inflation compensation)")
EXPECTED_VALUE_BIAS = (
    "the brute-force expected-value reference is biased the same way ({reference:+.1f} m "
    "against the optimizer's {optimized:+.1f} m on the same {runs} draws): maximizing the "
    "expected inverse cost when the scatter grows with the time under the main favours lower "
    "deployments (the thesis's own remark on Fig. 5.17): for a Gaussian of variance s^2 the "
    "optimum lies short by about (sigma_psi^2 + sigma_w^2) d - sigma_psi^2 d / 2 for a "
    "main-canopy drift d, i.e. ~4-5 m for d ~ 700 m with Appendix B's sigma_psi = 0.087 rad "
    "and sigma_w = 0.05 (the crosswind and along-wind spreads grow with d; E[cos psi] < 1 "
    "pulls the other way)")
MATCHED_UNCERTAINTY = ("planned without the wind-direction uncertainty the Fig. 5.5 runs do "
                       "not draw (the thesis plans with all three), the optimizer's mean "
                       "along-wind error is {error:+.1f} m")

# -- Table 5.1 (part 4) ---------------------------------------------------------------------------
STAND_IN_GEOMETRY = ("the exclusion rectangle and the wind profile are stand-ins (the thesis "
                     "gives neither), so hits and CEP depend on that geometry")
CASE7_ALONG_WIND = (
    ".  Case 7's impacts lie on average {case7} of the target (Case 6, planned without the "
    "zone: {case6}; Case 8, planned without uncertainty: {case8}): runs that must avoid the "
    "zone move along the wind to one of its ends, and with uncertainty the slices favour the "
    "upwind end (lower deployments, the thesis's remark on Fig. 5.17); that is what raises the "
    "CEP.  The fixed policy (Case 5) is itself at {case5_cep} m against the thesis's 186 m: "
    "most of every case's CEP is crosswind scatter (the 500 m box and the wind-direction draw "
    "over the whole drift), which no z_t changes")

# -- Cases 9 and 10 (part 5) ----------------------------------------------------------------------
CASE9_SPLIT = ("U1/U2 = {ratio:.2f} (ideal 2): sampling z_t* from phi_d (Eq. 36) matches the "
               "zones' masses only as well as the slices, diffused at altitude, resolve the "
               "zones' edges")
CASE9_NOMINAL = (
    "; with every drop nominal (no parameter drawn, {runs} drops) U1 gets {u1:.1%}: the 2 : 1 "
    "step is blurred once in the slices (they carry the main descent's uncertainty, so phi_d "
    "falls from U1's level to U2's over ~100 m of z_t) and again in flight, where the drawn "
    "C_d, wind scale and direction move each impact after deployment, so impacts near the "
    "boundary spill from U1 into U2")
SPILL = ("; {outside:.1%} land outside both zones: {crosswind:.1%} across the wind (beyond the "
         "zones' x extent, which no z_t changes), {along:.1%} along it (past the ends or in the "
         "gap)")
BINOMIAL_NOISE = " (95 % binomial noise: +-{noise:.1f} points)"
CASE10_APART = "the zones are smaller and apart"

# -- Table 5.2 (part 6) ---------------------------------------------------------------------------
ROADS_LINE_OF_CONTROL = (
    "the optimizer moves an impact only along its line of control, which the release box and "
    "the C_d, wind-scale and direction draws scatter; {beyond_opt} % of the optimized impacts "
    "(fixed {beyond_fixed} %) still land more than 50 m from a road: those whose line of "
    "control crosses no road within reach, or that drift off it under the main after "
    "deployment")
ROADS_THESIS_INSIDE = ("; the thesis's 71 % lies inside our 95 % paired bootstrap interval of "
                       "the reduction ({lo}-{hi} %)")

# -- back-propagation and BVP (parts 1, 2) --------------------------------------------------------
BACKPROP_BINS = "finite N and validation drops; the 60 x 60 bins of phi_xy^700"
BACKPROP_FUZZY = "the 60 x 60 bins blur the zone's edge (the thesis's 'fuzzy boundary')"

# -- the learning policy (part 7) -----------------------------------------------------------------
ORACLE_CEP = (
    "{reach} each drop's C_d, wind scale and direction and the wind error at its deployment "
    "altitude exactly, choosing per drop, lands an expected {fraction:.1%} (+-{fraction_sd:.1%}) "
    "of the runs within the target's {target:.1f} m (its CEP50 >= {causal:.1f} m, a cut of "
    "{causal_cut:.0%}); only a clairvoyant that also knows the wind below its deployment "
    "reaches {clairvoyant:.1f} m ({clairvoyant_cut:.0%}); the learning policy gets {gain:.0%} "
    "of the gain the oracle bound leaves")
OUT_OF_REACH = ("out of reach of any policy that decides on what it has seen: an oracle "
                "knowing")
WITHIN_REACH = "within reach in principle: an oracle knowing"
NO_BOUND = "no per-drop bound computed"
NO_HITS = "the thesis policy had no hits to cut in these runs"
HITS_OUT_OF_REACH = ("out of reach: even the per-drop oracle (C_d and the wind at the "
                     "deployment known) expects {hits:.1f} hits")
HITS_WITHIN_REACH = (
    "within reach in principle: the per-drop oracle (C_d and the wind at the deployment known) "
    "expects {hits:.2f} hits, so the hits left come from the posterior's uncertainty (the "
    "lag-limited wind at the deployment, the unknown C_d) against the objective's pull "
    "towards the target beside the zone")
HITS_CUT = ("{h0} -> {h1} hits of {runs}: paired difference {diff:+.0f} (95 % {ci}); "
            "{bound}")
UNIFORM_LOSS = ("the learning policy's CEP50 is {ratio:.2f} times the thesis policy's over "
                "{runs} runs")
PRIOR_DRIFT_MODEL = ("the prior-only expected-value optimizer's drift model (quasi-steady, "
                     "~3.5 m bias) is cruder than the thesis engine's predictor: ratio "
                     "{ratio:.2f} over {runs} runs")
