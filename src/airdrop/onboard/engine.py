"""The decision loop, vectorized over drops: validate, predict, evaluate phi_d(z), select.

One :class:`Engine` keeps per-drop memory (held decision, latch, last update time, update count)
in arrays indexed by a stable drop id; :class:`~airdrop.onboard.optimizer.OnboardOptimizer`
drives it for one drop, :class:`~airdrop.onboard.policy.OnboardPolicy` for a simulator batch.

Per update and drop (thesis Chapter 3, Fig. 3.8):

1. Sensor data that are not finite or not plausible (config limits) are rejected: the last valid
   decision is kept, or the default altitude used before any.
2. Candidates: ``z_min, z_min + step, ... <= top`` and ``top = min(z_max, h - z_inf)`` itself, so
   "deploy now" is always a candidate; the held decision is evaluated too.  Below
   ``z_min + z_inf`` there is no candidate: deploy now (transition reported as z_min).
3. phi_d(z) = slice z's density at the drogue position predicted at ``z + z_inf`` (where the main
   is deployed), moved on by the wind drift during inflation (``inflation_time_s``), optionally
   averaged over altitude with a Gaussian kernel (``smoothing_m``) against the slices' noise.
4. ``"argmax"`` (Eq. 35) with a hold rule; ``"sample"`` (Eq. 36) re-drawn at every update.
5. ``deploy_now`` when the measured altitude is within half an update's fall of
   ``z_t* + z_inf`` or below (the update nearest to it fires); latched.

Hold rule (arg max).  A decision, once made, is kept unless a candidate is strictly better:
``phi_d(best) > (1 + hysteresis) phi_d(held)``, both evaluated with the current prediction.  A
held decision whose deployment altitude has been passed between updates is evaluated as "now"
(``min(held, top)``); kept, it fires at once (the measured altitude is below its z_t* + z_inf)
instead of being dropped for a lower candidate, which would start the decision sliding down at
every update.  Among equal maxima (a plateau) the middle one is taken.

Sampling rule.  At every update z_t* is drawn afresh from phi_d on ``[z_min, top]`` (the thesis);
a draw within the altitude the package will fall before the next update (``|v_h| dt``) means
"deploy now".  With consistent predictions this is a hazard process whose deployment altitude
has density ``phi_d(z) / integral phi_d``, i.e. exactly Eq. (36); but z_t* reported between
updates is only the latest draw, not a plan, and prediction changes reshape the distribution
from then on.  The uniform behind a draw is a hash of ``(config.seed, drop id, the drop's update
count)`` (:func:`counter_uniform`), so a drop's decisions do not depend on which other drops are
updated with it, or in which order: a campaign split across processes draws as a serial one
given the same drop ids.

Cost.  Everything that depends only on the config is computed once (:meth:`Engine._prepare`):
the grid candidates' deployment altitudes are the same at every update, so their drift-table
and slice look-ups, inflation drift and smoothing kernel are precomputed, and an update looks up
each drop's start altitude once and predicts the "now" and held candidates only when they are
off the grid.
"""

from __future__ import annotations

import math

import numpy as np

from .config import OnboardConfig
from .numerical import predict_numerical
from .plateau import middle_of, plateau_mask, plateau_middle
from .quasi_steady import DriftTable
from .status import Status

_TOL_M = 1e-9
#: Grid candidates per column block of the smoothing kernel's banded matrix.
_BLOCK = 32
#: Largest matrix product (multiply-adds) in the smoothing: OpenBLAS uses one thread below
#: 65536 x 4.
_MAX_PRODUCT = 120_000


_MASK64 = (1 << 64) - 1
_GAMMA = 0x9E3779B97F4A7C15                 # splitmix64's increment (odd)
_MIX = (0xBF58476D1CE4E5B9, 0x94D049BB133111EB)


def _fmix_int(z: int) -> int:
    """splitmix64's finalizer on a Python int (a bijection of 64-bit integers)."""
    z ^= z >> 30
    z = (z * _MIX[0]) & _MASK64
    z ^= z >> 27
    z = (z * _MIX[1]) & _MASK64
    return z ^ (z >> 31)


def _fmix(z):
    """:func:`_fmix_int` on a uint64 array (numpy wraps array arithmetic modulo 2^64)."""
    z = z ^ (z >> np.uint64(30))
    z *= np.uint64(_MIX[0])
    z ^= z >> np.uint64(27)
    z *= np.uint64(_MIX[1])
    z ^= z >> np.uint64(31)
    return z


def counter_uniform(seed: int, ids, counter):
    """Uniform numbers in [0, 1) (53 bits) from ``(seed, drop id, counter)``: element
    ``counter`` of the splitmix64 stream keyed by ``seed`` and the drop id, so a drop's
    numbers do not depend on which other drops are drawn with it, or in which order.

    ``ids`` and ``counter`` are non-negative integer arrays of one shape.
    """
    key = np.uint64(_fmix_int((int(seed) + _GAMMA) & _MASK64))
    ids = np.asarray(ids).astype(np.uint64).reshape(-1)
    counter = np.asarray(counter).astype(np.uint64).reshape(-1)
    stream = _fmix(ids * np.uint64(_GAMMA) + key)           # distinct per drop id
    r = _fmix(stream + (counter + np.uint64(1)) * np.uint64(_GAMMA))
    return (r >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)


def to_float(value) -> float:
    """``float(value)``, or NaN for anything that is not a real number."""
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        return float("nan")
    return v


class Engine:
    """Vectorized optimizer state and update for drops identified by integer ids (>= 0)."""

    def __init__(self, config: OnboardConfig):
        self.cfg = config
        c = config
        k = int(np.floor((c.z_max_m - c.z_min_m) / c.candidate_step_m + 1e-9))
        self.grid = c.z_min_m + c.candidate_step_m * np.arange(k + 1)
        self.drift = DriftTable(c.wind, c.drogue, c.max_altitude_m + 2 * c.drift_step_m,
                                c.drift_step_m, c.ground_elevation_m)
        self.last_error = None
        self._prepare()
        self.reset()

    def _prepare(self):
        """What every update repeats for the grid candidates, computed once per config: their
        deployment altitudes' drift-table look-ups and inflation drift, their slice look-ups,
        and the smoothing kernel."""
        c = self.cfg
        g = self.grid
        k = g.size
        self._deploy_g = g + c.z_inf_m
        # the grid, plus z_max when it is not a grid candidate ("now" early in the descent)
        self._gz = g if g[-1] == c.z_max_m else np.append(g, c.z_max_m)
        self._pos_lo = np.array([-c.max_distance_m, -c.max_distance_m, c.min_altitude_m])
        self._pos_hi = np.array([c.max_distance_m, c.max_distance_m, c.max_altitude_m])
        if c.inflation_time_s > 0:
            wn, we, _ = c.wind.at(g + 0.5 * c.z_inf_m)
            self._inflate_g = (wn * c.inflation_time_s, we * c.inflation_time_s)
        else:
            self._inflate_g = (np.zeros(k), np.zeros(k))
        self._fixed = self.drift.fixed(self._deploy_g, self._inflate_g)
        self._slices = c.table.fixed(g)
        self._kernel = None
        if c.smoothing_m > 0:
            sig = c.smoothing_m / c.candidate_step_m
            r = min(int(np.ceil(3.0 * sig)), k - 1)
            w = np.exp(-0.5 * (np.arange(r + 1) / sig) ** 2)
            # the truncated kernel as a banded matrix, in column blocks of _BLOCK grid
            # candidates: out[:, b0:b1] = phi[:, lo:hi] @ band[lo:hi, b0:b1]
            blocks = []
            for b0 in range(0, k, _BLOCK):
                b1 = min(b0 + _BLOCK, k)
                lo, hi = max(b0 - r, 0), min(b1 + r, k)
                d = np.abs(np.arange(lo, hi)[:, None] - np.arange(b0, b1)[None, :])
                blocks.append((b0, b1, lo, hi, np.where(d <= r, w[np.minimum(d, r)], 0.0)))
            rows = max(1, _MAX_PRODUCT // max(b[4].size for b in blocks))
            dense = None
            if k * k <= _MAX_PRODUCT:
                d = np.abs(np.arange(k)[:, None] - np.arange(k)[None, :])
                dense = np.where(d <= r, w[np.minimum(d, r)], 0.0)
            self._kernel = (blocks, rows, dense)
            self._den = self._convolve(np.ones((1, k)))[0]
            # weights of the "now" and held candidates when they sit on the grid or at z_max
            self._wtab = None
            if k <= 512:
                self._wtab = np.exp(-0.5 * ((self._gz[:, None] - g[None, :]) / c.smoothing_m)
                                    ** 2)

        # arg-max refinement on the B-spline: a window of grid offsets (search +- refine_m,
        # plus the kernel's reach) and the kernel as a (window, search) matrix
        self._refine_win = None
        if c.refine_m > 0 and c.selection == "argmax":
            rc = int(np.ceil(c.refine_m / c.candidate_step_m - 1e-9))
            r = 0
            if c.smoothing_m > 0:
                sig = c.smoothing_m / c.candidate_step_m
                r = min(int(np.ceil(3.0 * sig)), k - 1)
            offs = np.arange(-(rc + r), rc + r + 1)
            d = np.arange(offs.size)[:, None] - (r + np.arange(2 * rc + 1))[None, :]
            band = (np.exp(-0.5 * (d / sig) ** 2) * (np.abs(d) <= r) if r > 0 else
                    (d == 0).astype(float))
            self._refine_win = (offs, r, band)
            self._gslice = c.table.slice_index(g)          # None unless the grid is on slices

    def reset(self):
        """Forget every drop (a new descent)."""
        self.held = np.full(0, np.nan)
        self.last_z = np.full(0, np.nan)
        self.last_code = np.zeros(0, dtype=np.int64)
        self.deployed = np.zeros(0, dtype=bool)
        self.last_time = np.full(0, np.nan)
        self.updates = np.zeros(0, dtype=np.uint64)     # per drop: updates seen so far

    def _ensure(self, size):
        have = self.held.size
        if size <= have:
            return
        extra = size - have
        self.held = np.concatenate([self.held, np.full(extra, np.nan)])
        self.last_z = np.concatenate([self.last_z, np.full(extra, np.nan)])
        self.last_code = np.concatenate([self.last_code, np.zeros(extra, dtype=np.int64)])
        self.deployed = np.concatenate([self.deployed, np.zeros(extra, dtype=bool)])
        self.last_time = np.concatenate([self.last_time, np.full(extra, np.nan)])
        self.updates = np.concatenate([self.updates, np.zeros(extra, dtype=np.uint64)])

    # -- the update ------------------------------------------------------------------------------
    def step(self, ids, time_s, pos, vel, detail=False):
        """Update drops ``ids`` (int array (N,)) with measurements ``pos``, ``vel`` (N, 3).

        Returns ``(z_t, deploy_altitude, deploy_now, status_code, detail)``; never raises for
        any float input (``detail`` is ``(candidates, phi)`` of the first drop when asked).
        """
        c = self.cfg
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        n = ids.size
        time_s = to_float(time_s)
        with np.errstate(all="ignore"):
            h = None
            try:
                if n:
                    self._ensure(int(ids.max()) + 1)
                pos = np.asarray(pos, float).reshape(n, 3)
                vel = np.asarray(vel, float).reshape(n, 3)
                h = pos[:, 2].copy()
                z, code, info = self._decide(ids, time_s, pos, vel, detail)
            except Exception as exc:  # noqa: BLE001 - the flight loop must never stop
                self.last_error = f"{type(exc).__name__}: {exc}"
                try:
                    held = self.held[ids]
                except Exception:  # noqa: BLE001
                    held = np.full(n, np.nan)
                keep = np.isfinite(held)
                z = np.where(keep, held, c.default_altitude_m)
                code = np.where(keep, Status.INTERNAL_ERROR_HELD,
                                Status.INTERNAL_ERROR_DEFAULT).astype(np.int64)
                info = None
                if h is None:
                    h = np.full(n, np.nan)
            z = np.where(np.isfinite(z), z, c.default_altitude_m)
            z = np.minimum(np.maximum(z, c.z_min_m), c.z_max_m)
            ok = code == Status.OK
            choice = z
            if c.terrain is not None:
                z, code = self._terrain_floor(pos, n, z, code)
            dep = z + c.z_inf_m
            # (comparisons are False for NaN, so these also reject non-finite altitudes)
            alt_ok = (h >= c.min_altitude_m) & (h <= c.max_altitude_m)
            try:
                latched = self.deployed[ids]
                now = latched | (alt_ok & (h <= dep + self._half_step(ids, time_s, vel)))
                # the hold rule keeps the optimizer's own choice, not the floor it was raised to
                if ok.all():
                    self.held[ids] = choice
                else:
                    self.held[ids[ok]] = choice[ok]
                self.last_z[ids] = z
                self.last_code[ids] = code
                self.deployed[ids] = now
                if np.isfinite(time_s):
                    self.last_time[ids] = time_s
                self.updates[ids] += np.uint64(1)
            except Exception as exc:  # noqa: BLE001
                self.last_error = f"{type(exc).__name__}: {exc}"
                now = alt_ok & (h <= dep)
        return z, dep, now, code, info

    def _terrain_floor(self, pos, n, z, code):
        """Raise ``z`` to ``min_height_agl_m`` above the ground under each package's measured
        position (above the table's highest ground where that is unknown) and say so in the
        codes of drops the optimizer had decided for (``OK``); never raises."""
        c = self.cfg
        try:
            xy = np.asarray(pos, dtype=float).reshape(n, 3)[:, :2]
        except Exception:  # noqa: BLE001 - unreadable position: the ground is unknown
            xy = np.full((n, 2), np.nan)
        try:
            g, known = c.terrain.height(xy[:, 0], xy[:, 1])
            floor = np.where(known, g + c.min_height_agl_m, c.terrain_ceiling_m)
        except Exception as exc:  # noqa: BLE001
            self.last_error = f"{type(exc).__name__}: {exc}"
            known = np.zeros(n, dtype=bool)
            floor = np.full(n, c.terrain_ceiling_m)
        raised = ~(z >= floor)
        out = np.where(raised, floor, z)
        was_ok = code == Status.OK
        code = np.where(was_ok & ~known, Status.TERRAIN_UNKNOWN,
                        np.where(was_ok & raised, Status.TERRAIN_FLOOR, code)).astype(np.int64)
        return out, code

    def _half_step(self, ids, t, vel):
        """Half the altitude a drop falls before its next update [m]: deploying once the
        measured altitude is within it of ``z_t* + z_inf`` fires at the update nearest to
        that altitude, not the first one past it (which would open the main on average half
        an update low, and land that much short: ~2 m at 42 m/s and 10 Hz)."""
        c = self.cfg
        try:
            dt = t - self.last_time[ids]
            dt = np.where(np.isfinite(dt) & (dt > 0) & (dt <= 100 * c.update_interval_s), dt,
                          c.update_interval_s)
            v = -np.asarray(vel, float).reshape(ids.size, 3)[:, 2]
            out = 0.5 * np.where(np.isfinite(v) & (v > 0) & (v <= c.max_speed_ms), v, 0.0) * dt
            return np.where(np.isfinite(out), out, 0.0)
        except Exception:  # noqa: BLE001 - a refinement only; the flight loop must not stop
            return 0.0

    def _sane(self, t, pos, vel):
        """Rows whose measurements are plausible (config limits), all finite: the range
        checks are False for NaN and for infinities, and an infinite or NaN velocity component
        makes the speed so."""
        c = self.cfg
        if not math.isfinite(t):
            return np.zeros(pos.shape[0], dtype=bool)
        ok = (pos >= self._pos_lo) & (pos <= self._pos_hi)
        speed = np.sqrt(np.sum(vel * vel, axis=1))
        return ok.all(axis=1) & (speed <= c.max_speed_ms)

    def _decide(self, ids, t, pos, vel, detail):
        c = self.cfg
        n = ids.size
        h = pos[:, 2]
        sane = self._sane(t, pos, vel)
        latched = self.deployed[ids]
        held = self.held[ids]
        top = np.minimum(c.z_max_m, h - c.z_inf_m)
        run = sane & ~latched & (top >= c.z_min_m)      # top is finite where sane
        if run.all():
            return self._optimize(ids, t, pos, vel, top, held, detail)
        z = np.full(n, c.default_altitude_m)
        code = np.full(n, Status.INVALID_SENSORS_DEFAULT, dtype=np.int64)

        keep = np.isfinite(held)
        bad = ~sane & ~latched
        z[bad] = np.where(keep, held, c.default_altitude_m)[bad]
        code[bad] = np.where(keep, Status.INVALID_SENSORS_HELD,
                             Status.INVALID_SENSORS_DEFAULT)[bad]
        low = sane & ~latched & (top < c.z_min_m)
        z[low] = c.z_min_m
        code[low] = Status.BELOW_WINDOW
        z[latched] = self.last_z[ids][latched]
        code[latched] = self.last_code[ids][latched]
        info = None
        if run.any():
            r = np.flatnonzero(run)
            zr, cr, info = self._optimize(ids[r], t, pos[r], vel[r], top[r], held[r],
                                          detail and r[0] == 0)
            z[r] = zr
            code[r] = cr
        return z, code, info

    def _optimize(self, ids, t, pos, vel, top, held, detail):
        c = self.cfg
        n = ids.size
        g = self.grid
        k = g.size
        smooth = c.smoothing_m > 0
        held_eff = np.minimum(held, top)                # NaN without a held decision
        has_held = held_eff >= c.z_min_m - _TOL_M
        # the two per-drop candidates: "now" (top) and the held decision (z_min if none)
        ze = np.stack([top, np.where(has_held, held_eff, c.z_min_m)], axis=1)
        col, wrow = self._grid_index(ze)
        xy = self._grid_positions(pos, vel, smooth)
        # phi_d: the grid candidates (all of them, above the window along the backward-extended
        # path, so the kernel average at the top of the window stays centred), then the two
        if np.isfinite(xy.sum()):
            use_g = None
            phi_g = c.table.density_fixed_xy(xy, self._slices)
        else:
            use_g = np.isfinite(xy).all(axis=0)
            phi_g = c.table.density_along(xy[0], xy[1], g)
            phi_g = np.where(use_g & np.isfinite(phi_g), phi_g, 0.0)
        # on the grid a per-drop candidate is that grid candidate; elsewhere it is predicted
        rows = np.arange(n)[:, None]
        on = col >= 0
        colc = np.maximum(col, 0)
        phi_e = phi_g[rows, colc]
        use_e = on if use_g is None else on & use_g[rows, colc]
        if not on.all():
            r, j = np.nonzero(~on)
            xe, ye = self._positions(pos[r], vel[r], ze[r, j][:, None], smooth)
            p = c.table.density_along(xe, ye, ze[r, j][:, None])[:, 0]
            ok = np.isfinite(xe[:, 0]) & np.isfinite(ye[:, 0]) & np.isfinite(p)
            phi_e[r, j] = np.where(ok, p, 0.0)
            use_e[r, j] = ok
        use_e[:, 1] &= has_held
        phi_e *= use_e                                  # (finite, >= 0)
        if smooth:
            phi_g, phi_e = self._smooth(phi_g, phi_e, use_g, use_e, ze, wrow)

        if c.selection == "argmax" and n == 1:
            z, found = self._argmax_one(phi_g[0], phi_e[0], bool(has_held[0]), float(top[0]),
                                        held)
        else:
            valid_g = g <= top[:, None] + _TOL_M
            if c.selection == "argmax":
                z, found = self._argmax(phi_g, phi_e, valid_g, has_held, top, held)
            else:
                z, found = self._sample_window(ids, t, vel, phi_g, phi_e[:, 0], valid_g, top)
        if c.selection == "argmax" and self._refine_win is not None:
            # only where the refined choice could fire by the next update: it moves z by at
            # most refine_m, and until then the choice is re-made at every update anyway
            fall = 2.0 * np.abs(vel[:, 2]) * c.update_interval_s
            soon = pos[:, 2] - c.z_inf_m - z <= c.refine_m + fall + _TOL_M
            if soon.all():
                z = self._refine(xy, z, top, held, pos, vel)
            elif soon.any():
                i = np.flatnonzero(soon)
                z = z.copy()
                z[i] = self._refine(xy[:, i], z[i], top[i], held[i], pos[i], vel[i])
        if found.all():
            code = np.full(n, Status.OK, dtype=np.int64)
        else:
            keep = np.isfinite(held)
            z = np.where(found, z, np.where(keep, held, c.default_altitude_m))
            code = np.where(found, Status.OK, np.where(
                keep, Status.NO_DENSITY_HELD, Status.NO_DENSITY_DEFAULT)).astype(np.int64)
        info = None
        if detail:
            m = self._valid_count(top[0])               # the valid grid candidates, then "now"
            now = not (m == k and abs(top[0] - g[k - 1]) <= _TOL_M)   # or the top grid point
            info = (np.append(g[:m], top[:1]) if now else g[:m].copy(),
                    np.append(phi_g[0, :m], phi_e[0, :1]) if now else phi_g[0, :m].copy())
        return z, code, info

    def _sample_window(self, ids, t, vel, phi_g, phi_now, valid_g, top):
        """The sampling rule over the valid grid candidates and "now" (``phi_now``, (N,))."""
        n, k = top.size, self.grid.size
        cand = np.empty((n, k + 1))
        cand[:, :k] = self.grid
        cand[:, k] = top
        phi = np.empty((n, k + 1))
        phi[:, :k] = np.where(valid_g, phi_g, 0.0)
        phi[:, k] = phi_now
        valid = np.ones((n, k + 1), dtype=bool)
        valid[:, :k] = valid_g
        return self._sample(ids, t, vel, cand, phi, valid, top)

    def _refine(self, xy, z, top, held, pos, vel):
        """Redo the arg max near the bilinear choice ``z`` (N,) on the slices' quadratic
        B-spline: the grid candidates within ``refine_m`` of it, "now" and the held decision,
        each with the same kernel average (normalized over the window's entries), and the same
        hold rule.  ``xy`` (2, N, k) are the grid candidates' predicted positions."""
        c = self.cfg
        g = self.grid
        k = g.size
        n = z.size
        offs, r, band = self._refine_win
        # the window about the choice ("now" above the grid: about the top grid candidate)
        jb = np.rint((np.minimum(z, g[-1]) - g[0]) / c.candidate_step_m).astype(np.intp)
        jb = np.minimum(np.maximum(jb, 0), k - 1)
        j = jb[:, None] + offs[None, :]                          # (N, W)
        inwin = (j >= 0) & (j < k)
        jc = np.minimum(np.maximum(j, 0), k - 1)
        rows = np.arange(n)[:, None]
        px, py = xy[0][rows, jc], xy[1][rows, jc]
        if self._gslice is not None:
            phi = c.table.spline_on_slices(self._gslice[jc], px, py)
        else:
            phi = c.table.density_spline(px, py, g[jc])
        ok = inwin & np.isfinite(phi) & np.isfinite(px) & np.isfinite(py)
        phi = np.where(ok, phi, 0.0)
        okf = ok.astype(float)
        if r > 0:
            den = okf @ band
            sm = np.where(den > 0, (phi @ band) / np.where(den > 0, den, 1.0), 0.0)
        else:
            sm = phi
        cj = j[:, r:r + band.shape[1]]                           # the search part's grid index
        cjc = np.minimum(np.maximum(cj, 0), k - 1)
        valid = (cj >= 0) & (cj < k) & (g[cjc] <= top[:, None] + _TOL_M)
        # "now" and the held decision, at their own predicted positions, when they lie in the
        # search part of the window (there their kernel average is complete; elsewhere the
        # bilinear stage has already ruled on them)
        reach = (offs[-1] - r) * c.candidate_step_m + _TOL_M
        near = lambda a: np.abs(a - g[jb]) <= reach             # noqa: E731
        held_eff = np.minimum(held, top)
        has_held = (held_eff >= c.z_min_m - _TOL_M) & near(held_eff)
        now_in = near(top)
        ze = np.stack([top, np.where(has_held, held_eff, top)], axis=1)
        pe = np.zeros((n, 2))
        oke = np.zeros((n, 2), dtype=bool)
        # on the grid (the held decision nearly always): the grid candidate's own average
        col = np.rint((ze - g[jb][:, None]) / c.candidate_step_m).astype(np.intp) + offs[-1] - r
        on = (col >= 0) & (col < cj.shape[1])
        colc = np.minimum(np.maximum(col, 0), cj.shape[1] - 1)
        on &= np.abs(g[cjc[np.arange(n)[:, None], colc]] - ze) <= _TOL_M
        on &= (cj[np.arange(n)[:, None], colc] >= 0) & (cj[np.arange(n)[:, None], colc] < k)
        pe[on] = sm[np.arange(n)[:, None], colc][on]
        oke[on] = True
        # elsewhere, and needed: predicted and averaged with the window's grid around them
        need = ~on & np.stack([now_in, has_held], axis=1)
        if need.any():
            self._refine_off_grid(need, ze, pos, vel, jc, phi, okf, r > 0, pe, oke)
        score = np.concatenate([np.where(valid, sm, -1.0),
                                np.where(now_in & oke[:, 0], pe[:, 0], -1.0)[:, None]], axis=1)
        best_phi = score.max(axis=1)
        best = plateau_middle(score)
        m = cj.shape[1]
        best_z = np.where(best == m, top, g[cjc[np.arange(n), np.minimum(best, m - 1)]])
        held_phi = np.where(has_held & oke[:, 1], pe[:, 1], -1.0)
        switch = ~has_held | (best_phi > held_phi * (1.0 + c.hysteresis))
        out = np.where(switch, best_z, held)
        good = np.where(switch, best_phi, held_phi) > 0.0
        return np.where(good, out, z)

    def _refine_off_grid(self, need, ze, pos, vel, jc, phi, okf, smooth, pe, oke):
        """Fill ``pe`` and ``oke`` (N, 2) where ``need``: the spline density at the off-grid
        candidates ``ze`` (N, 2) ("now", held), at their own predicted positions, and with
        ``smooth`` its kernel average over the window's grid entries ``jc`` (N, W) whose
        densities are ``phi`` and validity ``okf`` (for :meth:`_refine`)."""
        c = self.cfg
        g = self.grid
        rr, cc = np.nonzero(need)
        zq = ze[rr, cc][:, None]
        xe, ye = self._positions(pos[rr], vel[rr], zq, c.smoothing_m > 0)
        pq = c.table.density_spline(xe, ye, zq)[:, 0]
        okq = np.isfinite(pq) & np.isfinite(xe[:, 0]) & np.isfinite(ye[:, 0])
        pq = np.where(okq, pq, 0.0)
        if smooth:
            # the kernel average of the window's grid about it: the smoothed curve there
            # (adding its own value, as the bilinear stage does, would favour an off-grid
            # "now" over the grid near a concave peak, where a point tops its average)
            w = np.exp(-0.5 * ((zq - g[jc[rr]]) / c.smoothing_m) ** 2) * okf[rr]
            den = w.sum(axis=1)
            pq = np.where(okq & (den > 0), (w * phi[rr]).sum(axis=1)
                          / np.where(den > 0, den, 1.0), 0.0)
        pe[rr, cc] = pq
        oke[rr, cc] = okq

    def _valid_count(self, top):
        """Number of grid candidates at or below ``top`` (float): the window's."""
        return int(np.searchsorted(self.grid, top + _TOL_M, side="right"))

    def _grid_index(self, ze):
        """``(col, row)`` (N, 2) of candidates ``ze`` (N, 2): their grid column where they are
        exactly a grid candidate, and their row of the smoothing weight table (the grid, plus
        z_max when it is not on the grid); -1 elsewhere."""
        gz = self._gz
        j = np.searchsorted(gz, ze)                     # gz[j - 1] < ze <= gz[j]
        np.minimum(j, gz.size - 1, out=j)
        row = np.where(gz[j] == ze, j, -1)
        if gz.size == self.grid.size:
            return row, row
        return np.where(row < self.grid.size, row, -1), row

    def _grid_positions(self, pos, vel, smooth):
        """Predicted drogue positions at the grid candidates' deployment altitudes ``grid +
        z_inf`` plus the wind drift during inflation, north and east stacked (2, N, k) [m]."""
        c = self.cfg
        h = pos[:, 2]
        if c.predictor == "numerical":
            deploy = np.broadcast_to(self._deploy_g, (h.size, self.grid.size))
            if not smooth:
                deploy = np.minimum(deploy, h[:, None])
            track = predict_numerical(np.concatenate([pos, vel], axis=1), c.wind, c.drogue,
                                      altitudes_m=deploy, ground_elevation_m=c.ground_elevation_m)
            return np.stack([track.x_m + self._inflate_g[0], track.y_m + self._inflate_g[1]])
        return self.drift.positions_fixed_xy(pos[:, :2].T, h, self.drift.start(h), self._fixed,
                                             vel, c.lag_correction)

    def _positions(self, pos, vel, zc, smooth):
        """Predicted drogue positions at the deployment altitudes of candidates ``zc`` (N, M)
        plus the wind drift during inflation, ``(x, y)`` (N, M) [m]."""
        c = self.cfg
        h = pos[:, 2]
        deploy = zc + c.z_inf_m
        if not smooth:
            deploy = np.minimum(deploy, h[:, None])
        if c.predictor == "numerical":
            track = predict_numerical(np.concatenate([pos, vel], axis=1), c.wind, c.drogue,
                                      altitudes_m=deploy, ground_elevation_m=c.ground_elevation_m)
            x, y = track.x_m, track.y_m
        else:
            x, y = self.drift.positions(pos[:, 0], pos[:, 1], h, self.drift.start(h), deploy, vel,
                                        c.lag_correction)
        if c.inflation_time_s > 0:
            wn, we, _ = c.wind.at(zc + 0.5 * c.z_inf_m)
            x = x + wn * c.inflation_time_s
            y = y + we * c.inflation_time_s
        return x, y

    def _convolve(self, p):
        """``sum_j w_|j| p[:, m + j]`` over the grid (zero beyond it, ``|j| <= 3 std``) for
        ``p`` (N, k): products with the banded kernel matrix, each small enough that BLAS
        keeps it on one thread (threads cost far more than they gain at this size, and a
        Monte Carlo campaign runs one process per core)."""
        blocks, rows, dense = self._kernel
        n, k = p.shape
        if dense is not None and n * k * k <= _MAX_PRODUCT:
            return p @ dense
        out = np.empty_like(p)
        for r0 in range(0, n, rows):
            r1 = min(r0 + rows, n)
            for b0, b1, lo, hi, band in blocks:
                np.matmul(p[r0:r1, lo:hi], band, out=out[r0:r1, b0:b1])
        return out

    def _smooth(self, phi_g, phi_e, use_g, use_e, ze, row):
        """Gaussian kernel average of phi_d over candidate altitude (std ``smoothing_m``).

        The grid candidates (N, k): truncated at 3 std, normalized over the used entries
        (``use_g``, None for all: they span the whole grid but for the table's ends, so the
        average is centred at the top of the window too).  The "now" and held candidates
        ``ze`` (N, 2): their own value plus the grid around them (untruncated weights);
        ``row`` is their weight-table row (:meth:`_grid_index`)."""
        if use_g is None:
            out_g = self._convolve(phi_g)
            out_g /= self._den
            vg = None
        else:
            vg = use_g.astype(float)
            den = self._convolve(vg)
            out_g = np.where(den > 0, self._convolve(phi_g) / np.where(den > 0, den, 1.0), 0.0)
        w = self._weights(ze, row)
        if vg is not None:
            w *= vg[:, None, :]
        num = np.einsum("ijk,ik->ij", w, phi_g) + phi_e
        den_e = w.sum(axis=2) + 1.0
        return out_g, np.where(use_e, num / den_e, 0.0)

    def _weights(self, ze, row):
        """Kernel weights ``exp(-(ze - grid)^2 / (2 smoothing_m^2))`` (N, 2, k); looked up
        for candidates on the grid or at z_max (``row`` from :meth:`_grid_index`: the "now"
        candidate high above the window is z_max)."""
        c = self.cfg
        g = self.grid
        if self._wtab is None:
            return np.exp(-0.5 * ((ze[:, :, None] - g) / c.smoothing_m) ** 2)
        w = self._wtab[row]
        off = row < 0
        if off.any():
            w[off] = np.exp(-0.5 * ((ze[off][:, None] - g[None, :]) / c.smoothing_m) ** 2)
        return w

    def _argmax(self, phi_g, phi_e, valid_g, has_held, top, held):
        c = self.cfg
        n, k = phi_g.shape
        score = np.empty((n, k + 1))
        score[:, :k] = phi_g
        np.copyto(score[:, :k], -1.0, where=~valid_g)
        score[:, k] = phi_e[:, 0]                   # "now" is always a candidate
        best_phi = np.max(score, axis=1)
        # ties (a plateau of maxima): take the middle one
        tie = plateau_mask(score)
        best = np.argmax(tie, axis=1)
        several = np.count_nonzero(tie, axis=1) > 1
        if several.any():
            r = np.flatnonzero(several)
            best[r] = middle_of(tie[r])
            best_phi = score[np.arange(n), best]
        best_z = np.where(best == k, top, self.grid[np.minimum(best, k - 1)])
        held_phi = np.where(has_held, phi_e[:, 1], -1.0)
        switch = ~has_held | (best_phi > held_phi * (1.0 + c.hysteresis))
        z = np.where(switch, best_z, held)      # a kept decision already passed fires as is
        found = np.where(switch, best_phi, held_phi) > 0.0
        return z, found

    def _argmax_one(self, phi_g, phi_e, has_held, top, held):
        """:meth:`_argmax` for one drop: ``phi_g`` (k,), ``phi_e`` (2,), ``held`` (1,)."""
        m = self._valid_count(top)
        score = np.append(phi_g[:m], phi_e[0])      # the window's grid candidates, then "now"
        best = plateau_middle(score)                # scores finite >= 0: there is a tie
        best_phi = float(score[best])
        held_phi = float(phi_e[1]) if has_held else -1.0
        if not has_held or best_phi > held_phi * (1.0 + self.cfg.hysteresis):
            z = top if best == m else float(self.grid[best])
            return np.array([z]), np.array([best_phi > 0.0])
        return held.copy(), np.array([held_phi > 0.0])

    def _sample(self, ids, t, vel, cand, phi, valid, top):
        c = self.cfg
        n = cand.shape[0]
        rows = np.arange(n)
        # ascending candidates; grid columns above the window sit at top with top's phi, so the
        # first of them carries the cell from the last grid altitude in the window up to top
        s = np.where(valid, cand, top[:, None])
        w = np.where(valid, phi, phi[:, -1:])
        mid = 0.5 * (s[:, 1:] + s[:, :-1])
        lo = np.concatenate([np.full((n, 1), c.z_min_m), mid], axis=1)
        hi = np.concatenate([mid, top[:, None]], axis=1)
        width = np.maximum(hi - lo, 0.0) + 1e-6 * valid
        mass = w * width
        cdf = np.cumsum(mass, axis=1)
        total = cdf[:, -1]
        found = total > 0.0
        # this drop's own uniform for this update: independent of the batch's make-up
        u = counter_uniform(c.seed, ids, self.updates[ids]) * total
        idx = np.minimum(np.sum(cdf <= u[:, None], axis=1), cand.shape[1] - 1)
        before = cdf[rows, idx] - mass[rows, idx]
        frac = np.clip((u - before) / np.where(mass[rows, idx] > 0, mass[rows, idx], 1.0),
                       0.0, 1.0)
        z = lo[rows, idx] + frac * (hi[rows, idx] - lo[rows, idx])
        dt = t - self.last_time[ids]
        dt = np.where(np.isfinite(dt) & (dt > 0) & (dt <= 100 * c.update_interval_s), dt,
                      c.update_interval_s)
        band = np.maximum(-vel[:, 2], 0.0) * dt
        z = np.where(z >= top - band - _TOL_M, top, z)
        return z, found
