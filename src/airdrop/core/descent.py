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
caller and passed in as tables indexed by half-level ``2k``, ``2k+1``, ``2k+2``.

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

import numba as nb
import numpy as np

from .dynamics import DIVERGED, RUNAWAY_SPEED_MS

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


@nb.njit(cache=True, parallel=True)
def descend_main(x0, y0, vx0, vy0, vh0, cd, wind_cos, wind_sin, wind_scale, dh, drag_coef, grav,
                 lvl_k, lvl_f, wind, out, path, record, slices, part0=0, part1=1 << 62):
    """Integrate N main-canopy descents from a common altitude to the ground.

    Parameters
    ----------
    x0, y0, vx0, vy0, vh0 : ndarray, shape (N,)
        Initial position [m] and velocity [m s-1] at the start altitude (``vh0 < 0``).
    cd, wind_cos, wind_sin, wind_scale : ndarray, shape (N,)
        Main drag coefficient and wind perturbation per sample (Eq. 22-26).
    dh : float
        Altitude step [m], positive; the number of steps is ``(len(drag_coef) - 1) // 2``.
    drag_coef, grav : ndarray, shape (2 n + 1,)
        Per half-level ``rho S / (2 (m + m_a))`` [m-1] and ``m g / (m + m_a)`` [m s-2].
    lvl_k, lvl_f : ndarray, shape (2 n + 1,)
        Wind-grid altitude cell index and fraction per half-level.  An empty ``lvl_f`` means the
        wind values are one horizontal plane per half-level, ``w[k, i, j, c]`` (``lvl_k`` is then
        ``0 .. 2n``): the interpolation in altitude was done once by the caller and each
        evaluation is bilinear (needs an x and a y axis of length > 1).
    wind : tuple
        Wind grid, see :mod:`airdrop.core.wind_interp`.
    out : ndarray, shape (N, 8)
        Written: ``x, y, t, vx, vy, vh, status, T`` at the ground (``T`` the SLE integral).
    path : ndarray, shape (N, n + 1, 3)
        Written when ``record``: ``x, y, t`` at every level (row 0 is the start altitude).
    slices : tuple
        ``(mode, stride, n_slices, mass, logphi_top, phi_ref, x_lo, inv_dx, y_lo, inv_dy,
        bounds, h_mass, h_phi, h_count)``, see the module docstring; ``bounds`` has shape
        ``(NCHUNK, n_slices, 4)``, the histograms ``(NCHUNK, n_slices, p, q)``.
    part0, part1 : int
        Only the blocks ``part0 .. part1 - 1`` of each chunk (see :func:`blocks_per_chunk`).
    """
    ax, ay, ah, w, uniform, origin, inv_spacing, clamp = wind
    n = x0.shape[0]
    nblocks = (n + BLOCK - 1) // BLOCK
    per_chunk = (nblocks + NCHUNK - 1) // NCHUNK
    for chunk in nb.prange(NCHUNK):
        first = chunk * per_chunk
        end = min(nblocks, first + min(per_chunk, part1))
        for blk in range(first + part0, end):
            # np.int64: a prange index is unsigned, and a second integer type would compile
            # _block twice
            _block(np.int64(blk * BLOCK), np.int64(min(n, (blk + 1) * BLOCK)), np.int64(chunk),
                   x0, y0, vx0, vy0, vh0, cd, wind_cos, wind_sin, wind_scale, dh, drag_coef,
                   grav, lvl_k, lvl_f, ax, ay, w, uniform[0], uniform[1], origin[0],
                   origin[1], inv_spacing[0], inv_spacing[1], clamp, out, path, record, slices)


def blocks_per_chunk(n):
    """Blocks in each of the ``NCHUNK`` chunks for ``n`` samples (the ``part`` range)."""
    nblocks = (n + BLOCK - 1) // BLOCK
    return (nblocks + NCHUNK - 1) // NCHUNK


@nb.njit(cache=True)
def _block(p0, p1, chunk, x0, y0, vx0, vy0, vh0, cd, wind_cos, wind_sin, wind_scale, dh,
           drag_coef, grav, lvl_k, lvl_f, ax, ay, w, ux_uniform, uy_uniform, ox, oy, ix, iy,
           clamp, out, path, record, slices):
    (mode, stride, n_slices, mass, logphi_top, phi_ref, x_lo, inv_dx, y_lo, inv_dy, bounds,
     h_mass, h_phi, h_count) = slices
    nx = ax.shape[0]
    ny = ay.shape[0]
    nh = w.shape[2]
    nsteps = (drag_coef.shape[0] - 1) // 2
    # MODE_BOUNDS_ACCEPTED: every lane's level positions until its end is known
    held = np.empty((n_slices if mode == MODE_BOUNDS_ACCEPTED else 0, 2, p1 - p0))

    def cell(axis, n, uni, o, inv, v):
        if n == 1:
            return 0, 0.0, True
        if v != v:  # NaN: no cell (int(NaN) would index anywhere)
            return 0, 0.0, False
        if uni:
            s = (v - o) * inv
            fi = math.floor(s)
            i = 0 if fi < 0.0 else (n - 2 if fi > n - 2 else int(fi))
            f = s - i
        else:
            i = np.searchsorted(axis, v, side="right") - 1
            i = 0 if i < 0 else (n - 2 if i > n - 2 else i)
            f = (v - axis[i]) / (axis[i + 1] - axis[i])
        good = True
        if f < 0.0:
            good = clamp or f > -1e-9
            f = 0.0
        elif f > 1.0:
            good = clamp or f < 1.0 + 1e-9
            f = 1.0
        return i, f, good

    def wind_lane(x, y, k, fh):
        i, fx, okx = cell(ax, nx, ux_uniform, ox, ix, x)
        j, fy, oky = cell(ay, ny, uy_uniform, oy, iy, y)
        i1 = i + 1 if nx > 1 else i
        j1 = j + 1 if ny > 1 else j
        k1 = k + 1 if nh > 1 else k
        gx, gy, gh = 1.0 - fx, 1.0 - fy, 1.0 - fh
        c00 = gx * gy
        c01 = gx * fy
        c10 = fx * gy
        c11 = fx * fy
        wn = (c00 * (gh * w[i, j, k, 0] + fh * w[i, j, k1, 0])
              + c01 * (gh * w[i, j1, k, 0] + fh * w[i, j1, k1, 0])
              + c10 * (gh * w[i1, j, k, 0] + fh * w[i1, j, k1, 0])
              + c11 * (gh * w[i1, j1, k, 0] + fh * w[i1, j1, k1, 0]))
        we = (c00 * (gh * w[i, j, k, 1] + fh * w[i, j, k1, 1])
              + c01 * (gh * w[i, j1, k, 1] + fh * w[i, j1, k1, 1])
              + c10 * (gh * w[i1, j, k, 1] + fh * w[i1, j, k1, 1])
              + c11 * (gh * w[i1, j1, k, 1] + fh * w[i1, j1, k1, 1]))
        wu = (c00 * (gh * w[i, j, k, 2] + fh * w[i, j, k1, 2])
              + c01 * (gh * w[i, j1, k, 2] + fh * w[i, j1, k1, 2])
              + c10 * (gh * w[i1, j, k, 2] + fh * w[i1, j, k1, 2])
              + c11 * (gh * w[i1, j1, k, 2] + fh * w[i1, j1, k1, 2]))
        return wn, we, wu, okx and oky

    def wind_plane(x, y, k):
        # bilinear on the wind plane of half-level k, already interpolated in altitude; the
        # planes are level-major (w[k, i, j, c]) so a block's lanes share one plane in cache
        i, fx, okx = cell(ax, nx, ux_uniform, ox, ix, x)
        j, fy, oky = cell(ay, ny, uy_uniform, oy, iy, y)
        c00 = (1.0 - fx) * (1.0 - fy)
        c01 = (1.0 - fx) * fy
        c10 = fx * (1.0 - fy)
        c11 = fx * fy
        wn = (c00 * w[k, i, j, 0] + c01 * w[k, i, j + 1, 0] + c10 * w[k, i + 1, j, 0]
              + c11 * w[k, i + 1, j + 1, 0])
        we = (c00 * w[k, i, j, 1] + c01 * w[k, i, j + 1, 1] + c10 * w[k, i + 1, j, 1]
              + c11 * w[k, i + 1, j + 1, 1])
        wu = (c00 * w[k, i, j, 2] + c01 * w[k, i, j + 1, 2] + c10 * w[k, i + 1, j, 2]
              + c11 * w[k, i + 1, j + 1, 2])
        return wn, we, wu, okx and oky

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
    st = np.empty((7, m))
    kk = np.empty((4, 7, m))
    tmp = np.empty((7, m))
    ok = np.ones(m, dtype=np.bool_)
    descending = np.ones(m, dtype=np.bool_)
    dead = np.zeros(m, dtype=np.bool_)
    last = np.empty((7, m))
    wbuf = np.empty((3, m))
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
    q = 0.5 * hs
    g = hs / 6.0
    for k in range(nsteps):
        lev = 2 * k
        for stage in range(4):
            src = st if stage == 0 else tmp
            lv = lev if stage == 0 else (lev + 1 if stage < 3 else lev + 2)
            kz = lvl_k[lv]
            fz = lvl_f[lv] if not planes else 0.0
            if planes:
                for b in range(m):
                    wn, we, wu, good = wind_plane(src[0, b], src[1, b], kz)
                    wbuf[0, b] = wn
                    wbuf[1, b] = we
                    wbuf[2, b] = wu
                    if not good:
                        ok[b] = False
            elif not constant_levels:
                for b in range(m):
                    wn, we, wu, good = wind_lane(src[0, b], src[1, b], kz, fz)
                    wbuf[0, b] = wn
                    wbuf[1, b] = we
                    wbuf[2, b] = wu
                    if not good:
                        ok[b] = False
            else:
                wn, we, wu, good = wind_lane(0.0, 0.0, kz, fz)
                for b in range(m):
                    wbuf[0, b] = wn
                    wbuf[1, b] = we
                    wbuf[2, b] = wu
            dcl = drag_coef[lv]
            gl = grav[lv]
            for b in range(m):
                vx = src[2, b]
                vy = src[3, b]
                vh = min(src[4, b], -0.1)  # a stalled lane stays finite; flagged below
                rx = vx - sc[b] * (cs[b] * wbuf[0, b] - sn[b] * wbuf[1, b])
                ry = vy - sc[b] * (sn[b] * wbuf[0, b] + cs[b] * wbuf[1, b])
                rh = vh - wbuf[2, b]
                c = dcl * cdl[b] * math.sqrt(rx * rx + ry * ry + rh * rh)
                inv = 1.0 / vh
                kk[stage, 0, b] = vx * inv
                kk[stage, 1, b] = vy * inv
                kk[stage, 2, b] = -c * rx * inv
                kk[stage, 3, b] = -c * ry * inv
                kk[stage, 4, b] = (-c * rh - gl) * inv
                kk[stage, 5, b] = inv
                kk[stage, 6, b] = 4.0 * c * inv
            if stage < 3:
                f = q if stage < 2 else hs
                for cc in range(7):
                    for b in range(m):
                        tmp[cc, b] = st[cc, b] + f * kk[stage, cc, b]
        for cc in range(7):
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
                for cc in range(7):
                    st[cc, b] = last[cc, b]
            elif not st[4, b] < -0.1:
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
    return (MODE_NONE, 1, 0, z1, z1, z1, z1, z1, z1, z1, z3, z4, z4, z4)
