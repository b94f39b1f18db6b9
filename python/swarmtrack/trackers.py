"""The four search strategies (C++ core) and `make_tracker`, which builds one by name."""
from __future__ import annotations

from swarmtrack._core import APF, APSOPF, PF, PSOPF, ApfOptions, ApsoOptions, Estimate, PfOptions, PsoOptions, Tracker

# name -> (tracker class, options class), in the paper's order of comparison
ALGORITHMS = {
    "pf": (PF, PfOptions),
    "apf": (APF, ApfOptions),
    "psopf": (PSOPF, PsoOptions),
    "apsopf": (APSOPF, ApsoOptions),
}


def make_tracker(name, likelihood, motion_prior, preset="default", **options) -> Tracker:
    """A tracker by name ('pf', 'apf', 'psopf', 'apsopf'): the preset's settings (swarmtrack.presets:
    "default" or "paper"), then the keyword arguments, go to its options class."""
    from swarmtrack.presets import preset_options
    key = str(name).lower()
    if key not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {name!r}: choose one of {', '.join(ALGORITHMS)}")
    cls, options_cls = ALGORITHMS[key]
    return cls(likelihood, motion_prior, options_cls(**{**preset_options(preset, key), **options}))


__all__ = ["ALGORITHMS", "APF", "APSOPF", "ApfOptions", "ApsoOptions", "Estimate", "PF", "PSOPF", "PfOptions",
           "PsoOptions", "Tracker", "make_tracker"]
