"""Data set specifications: one string that names a sequence, so experiment cells can travel to worker processes.

A spec is either a path (any layout `swarmtrack.datasets.load` knows, with optional load options such as the
HumanEva subject/action/trial) or the built-in synthetic default:

    synthetic                               the default walk (swarmtrack.synth.generate.default_sequence)
    synthetic:frames=60,noise=hard,seed=0   the same with other settings (frames, seed, noise, colour,
                                            backgrounds, width, height: the images' size)

Sequences are opened once per process and kept (the background models they learn are the expensive part).
"""
from __future__ import annotations

import functools
import json
from pathlib import Path

from swarmtrack.errors import FormatError

SYNTHETIC = "synthetic"
# The built-in default's settings for the demo and for a bare "synthetic"; see default_sequence.
SYNTHETIC_KEYS = {"frames": int, "seed": int, "noise": str, "colour": lambda s: s.lower() in ("1", "true", "yes"),
                  "backgrounds": int, "width": int, "height": int}


def is_synthetic(spec) -> bool:
    return isinstance(spec, str) and (spec == SYNTHETIC or spec.startswith(SYNTHETIC + ":"))


def parse_synthetic(spec: str) -> dict:
    """'synthetic:frames=60,noise=hard' -> {'frames': 60, 'noise': 'hard'} (ValueError on unknown keys)."""
    settings = {}
    body = spec[len(SYNTHETIC) + 1:] if ":" in spec else ""
    for item in filter(None, (s.strip() for s in body.split(","))):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in SYNTHETIC_KEYS:
            raise ValueError(f"data set {spec!r}: expected synthetic:KEY=VALUE,... with keys "
                             f"{', '.join(SYNTHETIC_KEYS)}; got {item!r}")
        try:
            settings[key] = SYNTHETIC_KEYS[key](value.strip())
        except ValueError:
            raise ValueError(f"data set {spec!r}: bad value for {key}: {value!r}") from None
    return settings


def synthetic_spec(**settings) -> str:
    """The spec string of the synthetic default with these settings (keys sorted, so equal settings compare equal)."""
    if not settings:
        return SYNTHETIC
    return SYNTHETIC + ":" + ",".join(f"{k}={settings[k]}" for k in sorted(settings))


def canonical(spec, load_options=None) -> str:
    """A stable description of (spec, load options), used as the data set's part of a run's configuration."""
    if is_synthetic(spec):
        return synthetic_spec(**parse_synthetic(spec))
    text = str(Path(spec).resolve())
    if load_options:
        text += " " + json.dumps(load_options, sort_keys=True)
    return text


def check(spec) -> None:
    """Fail early (FormatError / ValueError) on a spec that names no data set, before any work starts."""
    if is_synthetic(spec):
        parse_synthetic(spec)
        return
    path = Path(spec)
    if not path.exists():
        raise FormatError(path, "data set path does not exist")


@functools.lru_cache(maxsize=4)
def _open(spec: str, options_json: str):
    options = json.loads(options_json)
    if is_synthetic(spec):
        from swarmtrack.synth.generate import default_sequence
        return default_sequence(**parse_synthetic(spec))
    from swarmtrack.datasets import load
    return load(spec, **options)


def open_dataset(spec, load_options=None):
    """The Sequence named by spec (cached per process)."""
    check(spec)
    options = {k: v for k, v in (load_options or {}).items() if v is not None}
    if is_synthetic(spec):
        spec = synthetic_spec(**parse_synthetic(spec))
    else:
        spec = str(Path(spec).resolve())
    return _open(spec, json.dumps(options, sort_keys=True))
