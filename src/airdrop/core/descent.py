"""Main-canopy descent with altitude as the independent variable (fixed-step RK4 in h).

With ``h`` independent, every trajectory from ``h0`` ends exactly at ``h = 0`` after the same
number of steps, which is what the planner's back-propagation needs.  The state is
``(x, y, vx, vy, vh, t, T)`` with ``dX/dh = dX/dt / vh`` for the fully inflated main canopy of
Eq. (12), and ``T`` the Stochastic Liouville integral of Eq. (34) from the start altitude down:

    dT/dh = Tr(J) / vh,     Tr(J) = -4 c |V_rel|,     c = rho S C_d / (2 (m + m_a))

(the trace of the Jacobian of Eq. 12 with respect to the state: only the velocity derivatives of
the drag are on the diagonal; the wind and the density depend on position only).  The log joint
density at altitude h is ``log phi(h) = log phi_0 - T(0) + T(h)``.

Because all trajectories share the same altitudes, everything that depends on altitude only (air
density, apparent mass, the wind grid's vertical cell) is computed once per half-step level by the
caller and passed in as tables indexed by half-level ``2k``, ``2k+1``, ``2k+2``
(:class:`~airdrop.core.altitude_rk4.MainLevels`).  The stages, their slopes and the wind look-up
are those of :mod:`airdrop.core.altitude_rk4` and :mod:`airdrop.core.wind_interp`, which
:mod:`airdrop.core.shooting` uses too.

Samples are integrated in blocks of ``BLOCK`` lanes: each RK4 stage is evaluated for every lane
of the block before the next stage, so the CPU overlaps the latency chains of independent
samples.  Blocks are grouped into ``NCHUNK`` fixed chunks, each owning its own partial slice
arrays, so results do not depend on the number of threads.

A caller may run the blocks of every chunk in parts (``part0 .. part1``, block offsets within
each chunk), returning to Python between parts so that an interrupt is seen; each chunk still
visits its blocks in the same order, so the partial sums, and the results, are the same to the
bit as in one call.

A lane whose state turns non-finite or faster than
:data:`~airdrop.core.dynamics.RUNAWAY_SPEED_MS` is frozen at its last sound state, takes no more
part in the slices and ends with status ``DIVERGED``.

Slice modes (every ``stride`` steps, ``n_slices`` levels from the start altitude down):

* ``MODE_NONE``: integrate only;
* ``MODE_BOUNDS``: per chunk and level, the bounding box of samples with ``mass > 0``;
* ``MODE_BOUNDS_ACCEPTED``: the same, but only of the samples whose descent ends within a
  distance of their target (a BVP shot that converges: its trajectory is the final one, so no
  separate bounds pass is needed).  The ``x_lo`` and ``y_lo`` slots then hold the targets
  (N,) and ``inv_dx[0]`` the squared distance [m2]; a sample counts when it ends sound (not
  diverged, inside the wind data) with ``dx * dx + dy * dy < inv_dx[0]``.  Its positions on the
  levels are kept per block until its end is known;
* ``MODE_BIN``: per chunk and level, histograms of probability mass and, when ``h_phi`` and
  ``h_count`` have the histograms' shape, of ``exp(log phi - phi_ref[level])`` and of the count of
  samples with positive mass on the level's bins.
"""

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from .altitude_rk4 import MIN_DESCENT_MS, NSTATE, main_slope, stage_offsets
from .dynamics import DIVERGED, RUNAWAY_SPEED_MS
from .wind_interp import winds_on_half_level

OK = 0
LEFT_WIND_DOMAIN = 2
NOT_DESCENDING = 4

MODE_NONE = 0
MODE_BOUNDS = 1
MODE_BIN = 2
MODE_BOUNDS_ACCEPTED = 3

#: Samples integrated together by one thread.
BLOCK = 64
#: Fixed number of independent partial results (thread-count independent).
NCHUNK = 4


class SliceAccumulators(NamedTuple):
    """What :func:`descend_main` accumulates on the slice levels, and how (module docstring)."""

    #: ``MODE_NONE``, ``MODE_BOUNDS`` or ``MODE_BIN``.
    mode: int
    #: Altitude steps between slice levels.
    stride: int
    #: Number of slice levels, from the start altitude down.
    n_slices: int
    #: Probability mass of each sample [-], shape (N,).
    mass: np.ndarray
    #: ``log phi`` of each sample at the start altitude, shape (N,).
    logphi_top: np.ndarray
    #: Per slice level, the reference subtracted from ``log phi`` before ``exp``, (n_slices,).
    phi_ref: np.ndarray
    #: Per slice level, the north edge of the first bin [m] and the inverse bin width [m-1].
    x_lo: np.ndarray
    inv_dx: np.ndarray
    #: Per slice level, the east edge of the first bin [m] and the inverse bin width [m-1].
    y_lo: np.ndarray
    inv_dy: np.ndarray
    #: Per chunk and level, ``x_min, x_max, y_min, y_max`` [m], shape (NCHUNK, n_slices, 4).
    bounds: np.ndarray
    #: Per chunk and level, histograms (NCHUNK, n_slices, p, q) of the mass, of
    #: ``exp(log phi - phi_ref)`` and of the count of samples with positive mass.
    h_mass: np.ndarray
    h_phi: np.ndarray
    h_count: np.ndarray


@nb.njit(cache=True, parallel=True)
def descend_main(samples, levels, wind, out, path, record, slices, part0=0, part1=1 << 62):
    """Integrate N main-canopy descents from a common altitude to the ground.

    Parameters
    ----------
    samples : MainSamples
        Start state and perturbation of each sample
        (:class:`~airdrop.core.altitude_rk4.MainSamples`, Eq. 22-26; ``vh < 0``).
    levels : MainLevels
        Per half-level tables (:class:`~airdrop.core.altitude_rk4.MainLevels`); the number of
        steps is ``(len(levels.drag_per_m) - 1) // 2``.  An empty ``wind_fraction`` means the
        wind values are one horizontal plane per half-level (``wind_level`` is then
        ``0 .. 2n``): the interpolation in altitude was done once by the caller and each
        evaluation is bilinear.
    wind : WindGrid
        Wind grid, see :mod:`airdrop.core.wind_interp`.
    out : ndarray, shape (N, 8)
        Written: ``x, y, t, vx, vy, vh, status, T`` at the ground (``T`` the SLE integral).
    path : ndarray, shape (N, n + 1, 3)
        Written when ``record``: ``x, y, t`` at every level (row 0 is the start altitude).
    slices : SliceAccumulators
        See the module docstring; ``bounds`` has shape ``(NCHUNK, n_slices, 4)``, the
        histograms ``(NCHUNK, n_slices, p, q)``; :func:`no_slices` for a plain integration.
    part0, part1 : int
        Only the blocks ``part0 .. part1 - 1`` of each chunk (see :func:`blocks_per_chunk`).
    """
    n = samples.x_m.shape[0]
    nblocks = (n + BLOCK - 1) // BLOCK
    per_chunk = (nblocks + NCHUNK - 1) // NCHUNK
    for chunk in nb.prange(NCHUNK):
        first = chunk * per_chunk
        end = min(nblocks, first + min(per_chunk, part1))
        # a block's work arrays, allocated here so that _block runs without reference counting
        st = np.empty((NSTATE, BLOCK))
        tmp = np.empty((NSTATE, BLOCK))
        kk = np.empty((4, NSTATE, BLOCK))  # the slopes of the four stages
        last = np.empty((NSTATE, BLOCK))
        wbuf = np.empty((3, BLOCK))
        flags = np.empty((4, BLOCK), dtype=np.bool_)
        # MODE_BOUNDS_ACCEPTED: every lane's level positions until its end is known
        held = np.empty((slices.n_slices if slices.mode == MODE_BOUNDS_ACCEPTED else 0, 2,
                         BLOCK))
        for blk in range(first + part0, end):
            # np.int64: a prange index is unsigned, and a second integer type would compile
            # _block twice
            _block(np.int64(blk * BLOCK), np.int64(min(n, (blk + 1) * BLOCK)), np.int64(chunk),
                   samples, levels, wind, out, path, record, slices, st, tmp, kk, last, wbuf,
                   flags, held)


def blocks_per_chunk(n):
    """Blocks in each of the ``NCHUNK`` chunks for ``n`` samples (the ``part`` range)."""
    nblocks = (n + BLOCK - 1) // BLOCK
    return (nblocks + NCHUNK - 1) // NCHUNK


# _nrt=False: no reference counting (the work arrays come from the caller), so no atomic
# increments of the arrays every thread shares at each call of the wind look-up
@nb.njit(cache=True, _nrt=False)
def _block(p0, p1, chunk, samples, levels, wind, out, path, record, slices, st, tmp, kk, last,
           wbuf, flags, held):
    x0, y0, vx0, vy0, vh0, cd, wind_cos, wind_sin, wind_scale = samples
    dh = levels.step_m
    drag_coef = levels.drag_per_m
    grav = levels.gravity_ms2
    lvl_k = levels.wind_level
    lvl_f = levels.wind_fraction
    (mode, stride, n_slices, mass, logphi_top, phi_ref, x_lo, inv_dx, y_lo, inv_dy, bounds,
     h_mass, h_phi, h_count) = slices
    ax = wind.x_m
    ay = wind.y_m
    w = wind.velocity_ms
    clamp = wind.clamp
    ux, uy = wind.uniform[0], wind.uniform[1]
    ox, oy = wind.origin[0], wind.origin[1]
    ix, iy = wind.inv_spacing[0], wind.inv_spacing[1]
    nx = ax.shape[0]
    ny = ay.shape[0]
    nsteps = (drag_coef.shape[0] - 1) // 2
    def visit(level, st, m, dead):
        if mode == MODE_BOUNDS_ACCEPTED:
            for b in range(m):
                held[level, 0, b] = st[0, b]
                held[level, 1, b] = st[1, b]
        elif mode == MODE_BOUNDS:
            for b in range(m):
                if mass[p0 + b] > 0.0 and not dead[b]:
                    x = st[0, b]
                    y = st[1, b]
                    if x < bounds[chunk, level, 0]:
                        bounds[chunk, level, 0] = x
                    if x > bounds[chunk, level, 1]:
                        bounds[chunk, level, 1] = x
                    if y < bounds[chunk, level, 2]:
                        bounds[chunk, level, 2] = y
                    if y > bounds[chunk, level, 3]:
                        bounds[chunk, level, 3] = y
        elif mode == MODE_BIN:
            pbins = h_mass.shape[2]
            qbins = h_mass.shape[3]
            with_phi = h_phi.shape[0] == h_mass.shape[0] and h_phi.shape[1] == h_mass.shape[1]
            for b in range(m):
                if dead[b]:
                    continue
                i = int(math.floor((st[0, b] - x_lo[level]) * inv_dx[level]))
                j = int(math.floor((st[1, b] - y_lo[level]) * inv_dy[level]))
                if i == pbins:
                    i = pbins - 1
                if j == qbins:
                    j = qbins - 1
                if 0 <= i < pbins and 0 <= j < qbins:
                    h_mass[chunk, level, i, j] += mass[p0 + b]
                    if with_phi and mass[p0 + b] > 0.0:
                        h_count[chunk, level, i, j] += 1.0
                        h_phi[chunk, level, i, j] += math.exp(logphi_top[p0 + b] + st[6, b]
                                                              - phi_ref[level])

    m = p1 - p0
    ok = flags[0]
    descending = flags[1]
    dead = flags[2]
    good = flags[3]
    for b in range(m):
        ok[b] = True
        descending[b] = True
        dead[b] = False
    cdl = cd[p0:p1]
    cs = wind_cos[p0:p1]
    sn = wind_sin[p0:p1]
    sc = wind_scale[p0:p1]
    constant_levels = nx == 1 and ny == 1
    # planes: the caller passed w[:, :, half_level] already interpolated in altitude
    planes = nx > 1 and ny > 1 and lvl_f.shape[0] == 0
    for b in range(m):
        p = p0 + b
        st[0, b] = x0[p]
        st[1, b] = y0[p]
        st[2, b] = vx0[p]
        st[3, b] = vy0[p]
        st[4, b] = vh0[p]
        st[5, b] = 0.0
        st[6, b] = 0.0
        if record:
            path[p, 0, 0] = x0[p]
            path[p, 0, 1] = y0[p]
            path[p, 0, 2] = 0.0
    if mode != MODE_NONE and n_slices > 0:
        visit(0, st, m, dead)
    hs = -dh
    g = hs / 6.0

    for k in range(nsteps):
        for stage in range(4):
            src = st if stage == 0 else tmp
            dl, adv = stage_offsets(stage)
            lv = 2 * k + dl
            f = hs * adv
            kz = lvl_k[lv]
            fz = lvl_f[lv] if not planes else 0.0
            dcl = drag_coef[lv]
            gl = grav[lv]
            winds_on_half_level(ax, ay, w, ux, uy, ox, oy, ix, iy, clamp, planes, src,
                                1 if constant_levels else m, kz, fz, wbuf, good)
            if constant_levels:  # one wind for every lane
                wn, we, wu = wbuf[0, 0], wbuf[1, 0], wbuf[2, 0]
                for b in range(m):
                    d0, d1, d2, d3, d4, d5, d6 = main_slope(
                        src[2, b], src[3, b], src[4, b], wn, we, wu, sc[b], cs[b], sn[b], dcl,
                        cdl[b], gl)
                    kk[stage, 0, b] = d0
                    kk[stage, 1, b] = d1
                    kk[stage, 2, b] = d2
                    kk[stage, 3, b] = d3
                    kk[stage, 4, b] = d4
                    kk[stage, 5, b] = d5
                    kk[stage, 6, b] = d6
            else:
                for b in range(m):
                    if not good[b]:
                        ok[b] = False
                for b in range(m):
                    d0, d1, d2, d3, d4, d5, d6 = main_slope(
                        src[2, b], src[3, b], src[4, b], wbuf[0, b], wbuf[1, b], wbuf[2, b],
                        sc[b], cs[b], sn[b], dcl, cdl[b], gl)
                    kk[stage, 0, b] = d0
                    kk[stage, 1, b] = d1
                    kk[stage, 2, b] = d2
                    kk[stage, 3, b] = d3
                    kk[stage, 4, b] = d4
                    kk[stage, 5, b] = d5
                    kk[stage, 6, b] = d6
            if stage < 3:
                for cc in range(NSTATE):
                    for b in range(m):
                        tmp[cc, b] = st[cc, b] + f * kk[stage, cc, b]
        for cc in range(NSTATE):
            for b in range(m):
                last[cc, b] = st[cc, b]
                st[cc, b] += g * (kk[0, cc, b] + 2.0 * kk[1, cc, b] + 2.0 * kk[2, cc, b]
                                  + kk[3, cc, b])
        for b in range(m):
            if dead[b] or not (abs(st[2, b]) <= RUNAWAY_SPEED_MS
                               and abs(st[3, b]) <= RUNAWAY_SPEED_MS
                               and abs(st[4, b]) <= RUNAWAY_SPEED_MS
                               and math.isfinite(st[0, b]) and math.isfinite(st[1, b])
                               and math.isfinite(st[5, b]) and math.isfinite(st[6, b])):
                # frozen at its last sound state (which the stages of a step start from, so
                # the wind look-ups stay finite)
                dead[b] = True
                for cc in range(NSTATE):
                    st[cc, b] = last[cc, b]
            elif not st[4, b] < MIN_DESCENT_MS:
                descending[b] = False
        if record:
            for b in range(m):
                path[p0 + b, k + 1, 0] = st[0, b]
                path[p0 + b, k + 1, 1] = st[1, b]
                path[p0 + b, k + 1, 2] = st[5, b]
        if mode != MODE_NONE and (k + 1) % stride == 0 and (k + 1) // stride < n_slices:
            visit((k + 1) // stride, st, m, dead)
    for b in range(m):
        p = p0 + b
        out[p, 0] = st[0, b]
        out[p, 1] = st[1, b]
        out[p, 2] = st[5, b]
        out[p, 3] = st[2, b]
        out[p, 4] = st[3, b]
        out[p, 5] = st[4, b]
        out[p, 6] = OK if ok[b] else LEFT_WIND_DOMAIN
        if ok[b] and not descending[b]:
            out[p, 6] = NOT_DESCENDING
        if dead[b]:
            out[p, 6] = DIVERGED
        out[p, 7] = st[6, b]
    if mode == MODE_BOUNDS_ACCEPTED:
        for b in range(m):
            p = p0 + b
            ex = st[0, b] - x_lo[p]
            ey = st[1, b] - y_lo[p]
            if mass[p] > 0.0 and ok[b] and not dead[b] and ex * ex + ey * ey < inv_dx[0]:
                for level in range(n_slices):
                    x = held[level, 0, b]
                    y = held[level, 1, b]
                    if x < bounds[chunk, level, 0]:
                        bounds[chunk, level, 0] = x
                    if x > bounds[chunk, level, 1]:
                        bounds[chunk, level, 1] = x
                    if y < bounds[chunk, level, 2]:
                        bounds[chunk, level, 2] = y
                    if y > bounds[chunk, level, 3]:
                        bounds[chunk, level, 3] = y


def no_slices():
    """The ``slices`` argument for a plain integration."""
    z1 = np.zeros(1)
    z3 = np.zeros((1, 1, 4))
    z4 = np.zeros((1, 1, 1, 1))
    return SliceAccumulators(MODE_NONE, 1, 0, z1, z1, z1, z1, z1, z1, z1, z3, z4, z4, z4)
