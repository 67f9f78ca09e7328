"""Analyses of a walker's step map: gaits (periodic orbits), continuation and bifurcations, basins,
sweeps, and their scale-out."""

from bipedlab.passive.analysis.basins import Basin, basin, load_basin
from bipedlab.passive.analysis.bifurcation import attractor_diagram, period_doubling_cascade
from bipedlab.passive.analysis.continuation import continue_family, model_families, summarize_families
from bipedlab.passive.analysis.gaits import Gait, analyze_gait, find_gait, newton_fixed_point
from bipedlab.passive.analysis.sweeps import read_sweep, sweep

__all__ = [
    "Gait", "find_gait", "analyze_gait", "newton_fixed_point",
    "continue_family", "model_families", "summarize_families",
    "period_doubling_cascade", "attractor_diagram",
    "Basin", "basin", "load_basin", "sweep", "read_sweep",
]
