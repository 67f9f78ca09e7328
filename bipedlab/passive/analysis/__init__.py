"""Analyses of a walker's step map, top-down: periodic orbits (the period-k solver and its result
type), the continuation engine with its bifurcation locator, gaits found without a guess, the
period-doubling cascade and the attractor of long walks, basins, sweeps, and their scale-out.

Figures of these results are in :mod:`bipedlab.viz.passive_plots`.
"""

from bipedlab.passive.analysis.basins import Basin, BasinSpec, basin, load_basin
from bipedlab.passive.analysis.bifurcation import (
    AttractorDiagram,
    Branch,
    Cascade,
    attractor_diagram,
    bifurcation_diagram,
    cascade_slopes,
    period_doubling_cascade,
)
from bipedlab.passive.analysis.continuation import (
    Bifurcation,
    BifurcationKind,
    BranchEndError,
    EndReason,
    Family,
    FamilyEnd,
    FamilySummary,
    continue_family,
    follow,
    locate_bifurcation,
    period_doubled_orbit,
    summarize_families,
)
from bipedlab.passive.analysis.gaits import find_gait, flipped_seeds, model_families, scan_gaits
from bipedlab.passive.analysis.orbits import (
    CollapsedOrbitError,
    PeriodicOrbit,
    Retraction,
    analyze_orbit,
    newton_fixed_point,
    periodic_orbit,
)
from bipedlab.passive.analysis.sweeps import read_sweep, sweep

__all__ = [
    "PeriodicOrbit",
    "Retraction",
    "CollapsedOrbitError",
    "newton_fixed_point",
    "periodic_orbit",
    "analyze_orbit",
    "find_gait",
    "scan_gaits",
    "flipped_seeds",
    "model_families",
    "BifurcationKind",
    "EndReason",
    "Bifurcation",
    "Family",
    "FamilyEnd",
    "FamilySummary",
    "BranchEndError",
    "continue_family",
    "follow",
    "locate_bifurcation",
    "period_doubled_orbit",
    "summarize_families",
    "Branch",
    "Cascade",
    "AttractorDiagram",
    "period_doubling_cascade",
    "attractor_diagram",
    "bifurcation_diagram",
    "cascade_slopes",
    "Basin",
    "BasinSpec",
    "basin",
    "load_basin",
    "sweep",
    "read_sweep",
]
