"""What a wind file holds, as text rows and a figure (behind ``airdrop wind inspect``).

Figures are drawn with matplotlib's object API (no pyplot state) and written atomically.  A
profile is drawn as its north/east components and speed against altitude; a 3D grid as a
horizontal slice at one altitude: speed in colour, arrows for the direction the air moves
*towards*, east to the right and north up.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..io import atomic_path


def describe(field) -> list[tuple[str, str]]:
    """Rows ``(quantity, value)`` that say what was read: kind, levels, altitude range, extent,
    min/max horizontal speed (over the nodes), and the reader's source entries."""
    src = dict(getattr(field, "source", {}))
    w = field.velocity_ms
    speed = np.hypot(w[..., 0], w[..., 1])
    h = field.altitude_m
    rows = [("kind", str(src.pop("kind", field.kind))), ("wind field", field.kind),
            ("altitude levels", f"{h.size}"),
            ("altitude range [m AGL]", f"{h[0]:.1f} to {h[-1]:.1f}")]
    if field.x_m.size > 1:
        rows += [("grid nodes (x, y)", f"{field.x_m.size} x {field.y_m.size}"),
                 ("x extent (north) [m]", f"{field.x_m[0]:.0f} to {field.x_m[-1]:.0f}"),
                 ("y extent (east) [m]", f"{field.y_m[0]:.0f} to {field.y_m[-1]:.0f}"),
                 ("spacing x, y, altitude [m]",
                  f"{_step(field.x_m):g}, {_step(field.y_m):g}, {_step(h):g}")]
    k_min, k_max = np.unravel_index(np.argmin(speed), speed.shape), \
        np.unravel_index(np.argmax(speed), speed.shape)
    rows += [("min speed [m/s]", f"{speed.min():.2f} at {h[k_min[2]]:.0f} m"),
             ("max speed [m/s]", f"{speed.max():.2f} at {h[k_max[2]]:.0f} m"),
             ("vertical wind [m/s]", f"{w[..., 2].min():.2f} to {w[..., 2].max():.2f}")]
    track = getattr(field, "track", None)
    if track is not None and track.sizes.get("time_s", 0):
        rows.append(("drift track", f"{track.sizes['time_s']} fixes over "
                     f"{float(track.time_s[-1] - track.time_s[0]):.0f} s, lat "
                     f"{float(track.latitude_deg.min()):.3f} to "
                     f"{float(track.latitude_deg.max()):.3f}, lon "
                     f"{float(track.longitude_deg.min()):.3f} to "
                     f"{float(track.longitude_deg.max()):.3f}"))
    src.pop("times_in_file", None)
    rows.append(("altitude reference", altitude_reference(field)))
    for k in ("altitude_reference", "ground_elevation_m", "ground_elevation_source"):
        src.pop(k, None)
    for k, v in src.items():
        if isinstance(v, tuple):
            v = ", ".join(f"{x:.6g}" if isinstance(x, float) else str(x) for x in v)
        rows.append((k, str(v)))
    return rows


def altitude_reference(field) -> str:
    """One line: the reference of the field's altitudes, the file's, the ground elevation and
    how to override it (for ``wind inspect`` and the docs)."""
    src = getattr(field, "source", {})
    ref = src.get("altitude_reference")
    g = src.get("ground_elevation_m")
    if ref is None:
        return "levels above ground (the file does not say its reference)"
    if g is None:
        return (f"levels above ground (file: {ref}, ground elevation unknown); air density at "
                "[atmosphere] ground_elevation_m (default 0 m)")
    how = src.get("ground_elevation_source", "")
    return (f"levels above ground = file {ref} heights - ground {g:.1f} m ({how}); air density "
            "at that ground unless [atmosphere] ground_elevation_m is given")


def qc_rows(field) -> list[tuple[str, str, str, str, str]]:
    """The reader's QC table, rows ``(check, action, count, altitudes, detail)``."""
    report = getattr(field, "qc", None)
    return [] if report is None else report.rows()


def qc_verdict(field) -> str:
    """The reader's QC verdict line (``clean`` when it reported nothing)."""
    report = getattr(field, "qc", None)
    return "clean: no problems found" if report is None else report.verdict()


def _step(a) -> float:
    return float(np.median(np.diff(a))) if a.size > 1 else 0.0


def plot_wind(field, target, altitude_m=None, title: str | None = None):
    """Write a PNG: the profile, or a horizontal slice of a grid at ``altitude_m`` [m]
    (default: the level nearest half the data's top)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 6.0))
    ax = fig.add_subplot()
    w, h = field.velocity_ms, field.altitude_m
    if field.x_m.size == 1 and field.y_m.size == 1:
        p = w[0, 0]
        ax.plot(p[:, 0], h, label="north [m/s]")
        ax.plot(p[:, 1], h, label="east [m/s]")
        ax.plot(np.hypot(p[:, 0], p[:, 1]), h, "k", lw=1.5, label="speed [m/s]")
        ax.axvline(0.0, color="0.7", lw=0.8)
        ax.set_xlabel("wind [m/s]")
        ax.set_ylabel("altitude above ground [m]")
        ax.legend()
    else:
        a = float(h[-1] / 2) if altitude_m is None else float(altitude_m)
        if not h[0] <= a <= h[-1]:
            raise InputError("--altitude", a, f"must lie in the grid's altitudes [{h[0]:g}, "
                             f"{h[-1]:g}] m")
        X, Y = np.meshgrid(field.x_m, field.y_m, indexing="ij")
        ws = field.velocity(X.ravel(), Y.ravel(), np.full(X.size, a)).reshape(X.shape + (3,))
        km = 1e-3
        mesh = ax.pcolormesh(Y * km, X * km, np.hypot(ws[..., 0], ws[..., 1]), shading="auto",
                             cmap="viridis")
        fig.colorbar(mesh, ax=ax, label="horizontal speed [m/s]")
        step = max(1, int(np.ceil(max(X.shape) / 20)))
        sl = (slice(None, None, step), slice(None, None, step))
        ax.quiver(Y[sl] * km, X[sl] * km, ws[..., 1][sl], ws[..., 0][sl], color="white")
        ax.set_xlabel("y, east [km]")
        ax.set_ylabel("x, north [km]")
        ax.set_aspect("equal")
        title = title or f"wind at {a:.0f} m above ground"
    src = getattr(field, "source", {})
    ax.set_title(title or f"{src.get('kind', field.kind)} profile")
    fig.tight_layout()
    with atomic_path(target) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    return target
