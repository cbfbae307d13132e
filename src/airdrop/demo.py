"""`airdrop demo`: the bundled example end to end on real data.

A thesis Appendix B package dropped from 4,000 m through the wind profile a NOAA WP-3D dropsonde
measured east of Barbados (2020-01-17), the main opening at a fixed 625 m: one nominal drop with
its full history, then a Monte Carlo dispersion over the Appendix B uncertainties.
"""

from __future__ import annotations

import time
from importlib import resources
from pathlib import Path

import numpy as np

from . import io
from .plotting import plot_dispersion, plot_trajectory
from .scenario import Scenario, load_scenario


def demo_scenario() -> tuple[Scenario, Path]:
    """The bundled demo scenario and the folder its relative paths refer to."""
    path = Path(str(resources.files("airdrop") / "examples" / "demo.toml"))
    return load_scenario(path), path.parent


def run_demo(out_dir, runs: int | None = None) -> dict:
    """Run the demo, write its outputs into ``out_dir`` and return a summary dict."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scenario, base = demo_scenario()
    if runs is not None:
        scenario = scenario.model_copy(update={"simulation": scenario.simulation.model_copy(
            update={"runs": int(runs)})})
    t0 = time.perf_counter()
    nominal = scenario.model_copy(update={"simulation": scenario.simulation.model_copy(
        update={"runs": 1, "perturb": False})})
    one = nominal.simulate(base, record_history=True)
    many = scenario.simulate(base)
    elapsed = time.perf_counter() - t0

    io.write_text(out / "scenario.toml", scenario.to_toml())
    io.write_dataset(one.history, out / "history.nc")
    io.write_dataset(many.impacts.drop_vars("impact_velocity_ms"), out / "impacts.csv")
    plot_trajectory(one.history, out / "trajectory.png",
                    title="Nominal drop, P-3 dropsonde wind (2020-01-17)")
    plot_dispersion(many.impacts, out / "dispersion.png",
                    title=f"{scenario.simulation.runs} drops, Appendix B uncertainty")

    imp = one.impacts.isel(run=0)
    x, y = many.impacts.impact_x_m.values, many.impacts.impact_y_m.values
    r = np.hypot(x - x.mean(), y - y.mean())
    summary = {
        "scenario": scenario.name,
        "nominal_impact_north_m": float(imp.impact_x_m),
        "nominal_impact_east_m": float(imp.impact_y_m),
        "nominal_descent_time_s": float(imp.impact_time_s),
        "nominal_transition_altitude_m": float(imp.transition_altitude_m),
        "nominal_opening_time_s": float(imp.opening_time_s),
        "runs": int(scenario.simulation.runs),
        "mean_impact_north_m": float(x.mean()),
        "mean_impact_east_m": float(y.mean()),
        "cep50_about_mean_m": float(np.percentile(r, 50)),
        "cep90_about_mean_m": float(np.percentile(r, 90)),
        "seconds": elapsed,
    }
    lines = ["# airdrop demo", "", f"Scenario `{scenario.name}`: {scenario.description}.", "",
             "Wind: NOAA WP-3D dropsonde D20200117_143249 (ATOMIC/EUREC4A), bundled as "
             "`p3_dropsonde_20200117.csv` (pydropsonde example data, MIT licence).", "",
             "| quantity | value |", "|---|---|"]
    lines += [f"| {k} | {v:.2f} |" if isinstance(v, float) else f"| {k} | {v} |"
              for k, v in summary.items()]
    lines += ["", "Files: `scenario.toml` (rerun with `airdrop simulate`), `history.nc` (nominal "
              "drop), `impacts.csv` (all runs), `trajectory.png`, `dispersion.png`."]
    io.write_text(out / "summary.md", "\n".join(lines) + "\n")
    return summary


__all__ = ["run_demo", "demo_scenario"]
