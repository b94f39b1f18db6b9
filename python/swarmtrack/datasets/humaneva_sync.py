"""HumanEva synchronisation: `.ofs` files and the official rule (sync_stream.m) that merges all cameras of a
sequence into one dataset frame number F = 1, 2, ...

An `.ofs` holds three numbers: the first image frame `im_st`, the matching mocap frame `mc_st` and the mocap
frames per video frame `mc_sc` (all 1-based). The rule, over the cameras in the official order:
- the first camera with an `.ofs` sets the common mocap time `ct = mc_st` and starts at `im_st`; each later
  one starts at `im_st + (ct - mc_st) / mc_sc`; the common scaling `cs` is the mean of their `mc_sc`;
  a camera without an `.ofs` is disabled;
- then `ct -= cs * (min start - 1)` and every start is shifted so the smallest is 1; if that leaves `ct < 1`
  the starts move on by `(1 - ct) / cs` and `ct = 1`; starts are rounded.
Dataset frame F is video frame `start_c + F - 1` of camera c (1-based) and mocap position `ct + (F - 1) cs`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from swarmtrack.errors import FormatError
from swarmtrack.textfiles import read_numbers, write_atomically


def read_ofs(path):
    """(im_st, mc_st, mc_sc) of an .ofs file."""
    v = read_numbers(path, 3, "numbers (first image frame, matching mocap frame, mocap frames per video frame)")
    if v[2] <= 0:
        raise FormatError(path, f"mocap frames per video frame must be positive, got {v[2]}")
    return float(v[0]), float(v[1]), float(v[2])


def write_ofs(path, im_st, mc_st, mc_sc) -> None:
    write_atomically(path, f"{im_st!r}\n{mc_st!r}\n{mc_sc!r}\n")


@dataclass(frozen=True)
class Sync:
    """The merged synchronisation of a sequence."""
    start: dict             # camera -> 1-based video frame of dataset frame 1 (enabled cameras only)
    mocap_start: float      # mocap position (1-based, fractional) of dataset frame 1
    mocap_step: float       # mocap frames per dataset frame

    def video_frame(self, camera, F):
        """1-based video frame of camera at dataset frame F."""
        return self.start[camera] + np.asarray(F) - 1

    def mocap_position(self, F):
        return self.mocap_start + (np.asarray(F, dtype=float) - 1) * self.mocap_step


def merge(offsets) -> Sync:
    """offsets: list of (camera, (im_st, mc_st, mc_sc) or None for a missing .ofs), in the official order."""
    starts, scales = {}, []
    common_time = None
    for cam, ofs in offsets:
        if ofs is None:
            continue
        im_st, mc_st, mc_sc = ofs
        if common_time is None:
            common_time = mc_st
            starts[cam] = im_st
        else:
            starts[cam] = im_st + (common_time - mc_st) / mc_sc
        scales.append(mc_sc)
    if not starts:
        raise ValueError("no camera of this sequence has an .ofs synchronisation file")
    scaling = float(np.mean(scales))
    first = min(starts.values())
    common_time -= scaling * (first - 1)
    starts = {c: s - first + 1 for c, s in starts.items()}
    if common_time < 1:
        starts = {c: s - (common_time - 1) / scaling for c, s in starts.items()}
        common_time = 1.0
    # Round half away from zero, as MATLAB's round (Python's round is to even).
    return Sync({c: int(np.floor(s + 0.5)) for c, s in starts.items()}, float(common_time), scaling)
