"""Synthetic multi-camera sequences with exact ground truth: rig, subject, scene, renderer, motion.

`make_sequence(...)` builds a `swarmtrack.datasets.Sequence` in memory; `swarmtrack.datasets.ours.write`
puts one on disk; `default_sequence()` is the built-in default of `make demo`.
"""
from swarmtrack.synth.generate import default_sequence, make_sequence, prior_from_segments
from swarmtrack.synth.rig import default_rig, look_at
from swarmtrack.synth.scene import NOISE_LEVELS, Nuisance, parse_noise

__all__ = ["NOISE_LEVELS", "Nuisance", "default_rig", "default_sequence", "look_at", "make_sequence",
           "parse_noise", "prior_from_segments"]
