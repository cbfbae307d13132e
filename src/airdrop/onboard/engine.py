"""The decision loop, vectorized over drops: validate, predict, evaluate phi_d(z), select.

One :class:`Engine` keeps per-drop memory (held decision, latch, last update time) in arrays
indexed by a stable drop id; :class:`~airdrop.onboard.optimizer.OnboardOptimizer` drives it for
one drop, :class:`~airdrop.onboard.policy.OnboardPolicy` for a simulator batch.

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
5. ``deploy_now`` when the measured altitude is at or below ``z_t* + z_inf``; latched.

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
from then on.
"""

from __future__ import annotations

import numpy as np

from .config import OnboardConfig
from .numerical import predict_numerical
from .quasi_steady import DriftTable

OK = 0
STATUS_TEXT = {
    0: "ok",
    1: "fallback: invalid sensor data; keeping the last decision",
    2: "fallback: invalid sensor data; default altitude",
    3: "fallback: the predicted path meets no density; keeping the last decision",
    4: "fallback: the predicted path meets no density; default altitude",
    5: "fallback: below z_min + z_inf; deploy now",
    6: "fallback: internal error; keeping the last decision",
    7: "fallback: internal error; default altitude",
}
_TOL_M = 1e-9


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
        self.reset()

    def reset(self):
        """Forget every drop (a new descent)."""
        self.held = np.full(0, np.nan)
        self.last_z = np.full(0, np.nan)
        self.last_code = np.zeros(0, dtype=np.int64)
        self.deployed = np.zeros(0, dtype=bool)
        self.last_time = np.full(0, np.nan)
        self.rng = np.random.default_rng(self.cfg.seed)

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
        z = np.full(n, c.default_altitude_m)
        code = np.full(n, 7, dtype=np.int64)
        now = np.zeros(n, dtype=bool)
        info = None
        with np.errstate(all="ignore"):
            h = np.full(n, np.nan)
            try:
                self._ensure(int(ids.max()) + 1 if n else 0)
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
                code = np.where(keep, 6, 7).astype(np.int64)
                info = None
            z = np.where(np.isfinite(z), z, c.default_altitude_m)
            z = np.clip(z, c.z_min_m, c.z_max_m)
            dep = z + c.z_inf_m
            alt_ok = np.isfinite(h) & (h >= c.min_altitude_m) & (h <= c.max_altitude_m)
            try:
                latched = self.deployed[ids]
                now = latched | (alt_ok & (h <= dep))
                ok = code == OK
                self.held[ids[ok]] = z[ok]
                self.last_z[ids] = z
                self.last_code[ids] = code
                self.deployed[ids] = now
                if np.isfinite(time_s):
                    self.last_time[ids] = time_s
            except Exception as exc:  # noqa: BLE001
                self.last_error = f"{type(exc).__name__}: {exc}"
                now = alt_ok & (h <= dep)
        return z, dep, now, code, info

    def _decide(self, ids, t, pos, vel, detail):
        c = self.cfg
        n = ids.size
        h = pos[:, 2]
        speed = np.sqrt(np.sum(vel * vel, axis=1))
        sane = (np.all(np.isfinite(pos), axis=1) & np.all(np.isfinite(vel), axis=1)
                & (h >= c.min_altitude_m) & (h <= c.max_altitude_m)
                & (np.abs(pos[:, 0]) <= c.max_distance_m) & (np.abs(pos[:, 1]) <= c.max_distance_m)
                & (speed <= c.max_speed_ms) & np.isfinite(t))
        latched = self.deployed[ids]
        held = self.held[ids]
        top = np.minimum(c.z_max_m, h - c.z_inf_m)
        z = np.full(n, c.default_altitude_m)
        code = np.full(n, 2, dtype=np.int64)

        keep = np.isfinite(held)
        bad = ~sane & ~latched
        z[bad] = np.where(keep, held, c.default_altitude_m)[bad]
        code[bad] = np.where(keep, 1, 2)[bad]
        low = sane & ~latched & (top < c.z_min_m)
        z[low] = c.z_min_m
        code[low] = 5
        z[latched] = self.last_z[ids][latched]
        code[latched] = self.last_code[ids][latched]
        run = sane & ~latched & ~low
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
        held_eff = np.where(np.isfinite(held), np.minimum(held, top), np.nan)
        cand = np.empty((n, k + 2))
        cand[:, :k] = g
        cand[:, k] = top
        cand[:, k + 1] = held_eff
        valid = np.empty((n, k + 2), dtype=bool)
        valid[:, :k] = g[None, :] <= top[:, None] + _TOL_M
        valid[:, k] = True
        valid[:, k + 1] = np.isfinite(held_eff) & (held_eff >= c.z_min_m - _TOL_M)
        smooth = c.smoothing_m > 0
        if smooth:
            # all grid candidates are evaluated (above the window along the backward-extended
            # path) so the kernel average at the top of the window stays centred
            use = valid.copy()
            use[:, :k] = True
        else:
            use = valid
        zc = np.where(use, cand, c.z_min_m)
        deploy = zc + c.z_inf_m
        if not smooth:
            deploy = np.minimum(deploy, pos[:, 2:3])
        x, y = self._predict(pos, vel, deploy)
        if c.inflation_time_s > 0:
            wn, we, _ = c.wind.at(zc + 0.5 * c.z_inf_m)
            x = x + wn * c.inflation_time_s
            y = y + we * c.inflation_time_s
        phi = c.table.density_along(x, y, zc)
        use = use & np.isfinite(x) & np.isfinite(y)
        phi = np.where(use & np.isfinite(phi), phi, 0.0)
        if smooth:
            phi = self._smooth(phi, use, cand)
        phi = np.where(valid, phi, 0.0)

        if c.selection == "argmax":
            z, found = self._argmax(cand, phi, valid, held)
        else:
            z, found = self._sample(ids, t, vel, cand[:, :k + 1], phi[:, :k + 1],
                                    valid[:, :k + 1], top)
        keep = np.isfinite(held)
        z = np.where(found, z, np.where(keep, held, c.default_altitude_m))
        code = np.where(found, OK, np.where(keep, 3, 4)).astype(np.int64)
        info = None
        if detail:
            m = valid[0, :k + 1].copy()
            if k and m[k - 1] and abs(top[0] - g[k - 1]) <= _TOL_M:
                m[k] = False                        # "now" coincides with the top grid point
            info = (cand[0, :k + 1][m].copy(), phi[0, :k + 1][m].copy())
        return z, code, info

    def _smooth(self, phi, valid, cand):
        """Gaussian kernel average of phi_d over candidate altitude (std ``smoothing_m``),
        normalized over the ``valid`` entries (which span the whole grid but for the table's
        ends, so the average is centred at the top of the window too)."""
        c = self.cfg
        g = self.grid
        k = g.size
        sig = c.smoothing_m / c.candidate_step_m
        r = int(np.ceil(3.0 * sig))
        vg = valid[:, :k].astype(float)
        pg = phi[:, :k] * vg
        num = np.zeros_like(pg)
        den = np.zeros_like(pg)
        for j in range(-r, r + 1):
            w = np.exp(-0.5 * (j / sig) ** 2)
            lo, hi = max(0, -j), min(k, k - j)
            num[:, lo:hi] += w * pg[:, lo + j:hi + j]
            den[:, lo:hi] += w * vg[:, lo + j:hi + j]
        out = np.empty_like(phi)
        out[:, :k] = np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)
        # the "now" and held candidates: their own value plus the grid around them
        for col in (k, k + 1):
            w = np.exp(-0.5 * ((cand[:, col:col + 1] - g[None, :]) / c.smoothing_m) ** 2) * vg
            n_ = np.sum(w * pg, axis=1) + phi[:, col]
            d_ = np.sum(w, axis=1) + 1.0
            out[:, col] = np.where(valid[:, col], n_ / d_, 0.0)
        return out

    def _predict(self, pos, vel, deploy):
        c = self.cfg
        if c.predictor == "numerical":
            track = predict_numerical(np.concatenate([pos, vel], axis=1), c.wind, c.drogue,
                                      altitudes_m=deploy, ground_elevation_m=c.ground_elevation_m)
            x, y = track.x_m, track.y_m
        else:
            dx, dy = self.drift.displacement(pos[:, 2], deploy, vel, c.lag_correction)
            x, y = pos[:, :1] + dx, pos[:, 1:2] + dy
        return x, y

    def _argmax(self, cand, phi, valid, held):
        c = self.cfg
        k = cand.shape[1] - 2
        rows = np.arange(cand.shape[0])
        score = np.where(valid[:, :k + 1], phi[:, :k + 1], -1.0)
        best_phi = np.max(score, axis=1)
        # ties (a plateau of maxima): take the middle one
        tie = score >= best_phi[:, None] * (1.0 - 1e-12)
        count = np.cumsum(tie, axis=1)
        want = (count[:, -1] + 1) // 2
        best = np.argmax(count >= want[:, None], axis=1)
        best_phi = score[rows, best]
        best_z = cand[rows, best]
        has_held = valid[:, k + 1]
        held_phi = np.where(has_held, phi[:, k + 1], -1.0)
        switch = ~has_held | (best_phi > held_phi * (1.0 + c.hysteresis))
        z = np.where(switch, best_z, held)      # a kept decision already passed fires as is
        found = np.where(switch, best_phi, held_phi) > 0.0
        return z, found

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
        u = self.rng.random(n) * total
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
