"""Closed-loop Monte Carlo: campaigns of drops and the metrics that judge them (Chapter 5)."""

from .campaign import CampaignResult, CampaignSpec, run_campaign
from .export import impacts_to_csv, impacts_to_geojson, local_to_lonlat
from .metrics import (METRIC_LABELS, cep, distance_to_polylines, downwind_unit, fraction_in,
                      hits_in, impact_metrics, metric_rows, road_distances, wind_frame_errors)
from .statistics import bootstrap_ci, paired_bootstrap_ci, wilson_interval
from .reference import ExpectedValuePolicy, score_candidates

__all__ = ["CampaignResult", "CampaignSpec", "run_campaign", "bootstrap_ci", "cep", "distance_to_polylines", "fraction_in", "hits_in",
           "impact_metrics", "downwind_unit", "road_distances", "wind_frame_errors",
           "METRIC_LABELS", "metric_rows",
           "paired_bootstrap_ci", "wilson_interval", "ExpectedValuePolicy", "score_candidates",
           "impacts_to_csv", "impacts_to_geojson", "local_to_lonlat"]
