"""The Brown 31-DOF body model: the C++ model plus the Brown/PARSEC file formats."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from swarmtrack import _core
from swarmtrack.errors import FormatError
from swarmtrack.textfiles import format_rows, read_numbers, write_atomically

LIMB_NAMES = tuple(_core.limb_names)
JOINT_NAMES = tuple(_core.joint_names)
DOF_NAMES = tuple(_core.dof_names)
MARKER_NAMES = ("neck", "pelvis", "left_shoulder", "left_elbow", "left_wrist", "right_shoulder",
                "right_elbow", "right_wrist", "left_hip", "left_knee", "left_ankle", "right_hip",
                "right_knee", "right_ankle", "head_top")
N_DOF = 31


def _batched(method):
    """Accept one pose (31,) as well as a batch (n, 31); a single pose gives a single result."""
    def call(self, poses, *args, **kwargs):
        try:
            single = np.ndim(poses) == 1
        except ValueError:                 # ragged: the core's error names the argument
            single = False
        if single:
            return method(self, np.asarray(poses)[None, :], *args, **kwargs)[0]
        return method(self, poses, *args, **kwargs)
    call.__name__ = method.__name__
    call.__doc__ = method.__doc__
    return call


HEADING = 2  # q2, the global heading about the vertical
WHOLE_TURN = 2 * np.pi - 1e-3  # limits at least this wide span a whole turn (the core's rule for the heading)


class BodyModel(_core.BodyModel):
    """The Brown 31-DOF kinematic tree of 10 truncated elliptical cones (docs/design.md#body-model).

    Batch methods take poses of shape (n, 31) (or one pose (31,)) in radians and mm.
    BodyModel(limbs, lengths, motion_std, lower, upper, *, self_intersection_tolerance_mm=0,
    periodic_dofs=None): periodic_dofs lists the DOFs that are angles turning freely (docs/design.md#periodic-dofs);
    None makes the heading q2 periodic when its limits span a whole turn (2 pi or more), and nothing else.
    """

    @classmethod
    def default(cls) -> "BodyModel":
        """The built-in adult subject with joint limits that allow normal human motion."""
        limbs, lengths = _core.default_shape()
        motion_std, lower, upper = _core.default_pose_parameters()
        return cls(limbs, lengths, motion_std, lower, upper)

    @classmethod
    def from_brown_files(cls, shape_txt, pose_params_txt=None, periodic_dofs=None) -> "BodyModel":
        """Read BodyShapeParameters.txt (and PoseParameters.txt; defaults when None). periodic_dofs: the
        DOFs that turn freely (None: the heading, when its limits span a whole turn, as bodytrack's -pi..pi
        do; see BodyModel)."""
        shape = read_numbers(shape_txt, 58, "numbers (10 x 4 limb values, then 18 lengths)")
        if pose_params_txt is None:
            motion_std, lower, upper = _core.default_pose_parameters()
        else:
            p = read_numbers(pose_params_txt, 93, "numbers (31 std, 31 min, 31 max)")
            motion_std, lower, upper = p[:31], p[31:62], p[62:]
            for d in range(N_DOF):
                if lower[d] > upper[d]:
                    raise FormatError(pose_params_txt, f"DOF {d} ({DOF_NAMES[d]}): min {lower[d]:g} (item {32 + d}) > "
                                                       f"max {upper[d]:g} (item {63 + d}); need min <= max")
                if motion_std[d] < 0:
                    raise FormatError(pose_params_txt, f"DOF {d} ({DOF_NAMES[d]}): std {motion_std[d]:g} "
                                                       f"(item {d + 1}) is negative; need std >= 0")
        try:
            return cls(shape[:40].reshape(10, 4), shape[40:], motion_std, lower, upper, periodic_dofs=periodic_dofs)
        except ValueError as exc:
            raise FormatError(shape_txt, str(exc)) from None

    def write_brown_files(self, folder) -> None:
        """Write BodyShapeParameters.txt and PoseParameters.txt into folder."""
        folder = Path(folder)
        write_atomically(folder / "BodyShapeParameters.txt", format_rows(self.limbs) + format_rows(self.lengths))
        write_atomically(folder / "PoseParameters.txt",
                         format_rows(self.motion_std) + format_rows(self.lower) + format_rows(self.upper))

    def with_self_intersection_tolerance(self, mm) -> "BodyModel":
        """This model with a hard prior that lets limbs interpenetrate by up to mm (real limbs touch)."""
        return type(self)(self.limbs, self.lengths, self.motion_std, self.lower, self.upper,
                          self_intersection_tolerance_mm=float(mm), periodic_dofs=self.periodic_dofs)

    def with_periodic_dofs(self, dofs) -> "BodyModel":
        """This model with these DOFs periodic (angles that turn freely: their limits are kept for the
        files but never tested, and trackers take differences and means in them the short way round)."""
        return type(self)(self.limbs, self.lengths, self.motion_std, self.lower, self.upper,
                          self_intersection_tolerance_mm=self.self_intersection_tolerance_mm,
                          periodic_dofs=[int(d) for d in dofs])

    @staticmethod
    def default_pose() -> np.ndarray:
        """Standing upright at the world origin, facing +x, arms hanging (31,)."""
        return np.array(_core.BodyModel.default_pose_vector)

    limb_frames = _batched(_core.BodyModel.limb_frames)
    joint_centres = _batched(_core.BodyModel.joint_centres)
    markers = _batched(_core.BodyModel.markers)
    within_limits = _batched(_core.BodyModel.within_limits)
    self_intersecting = _batched(_core.BodyModel.self_intersecting)
    is_valid = _batched(_core.BodyModel.is_valid)
    pair_depths = _batched(_core.BodyModel.pair_depths)

    def __repr__(self):
        height = self.lengths[[3, 2, 0]].sum() + self.lengths[17]
        tolerance = self.self_intersection_tolerance_mm
        extra = f", self-intersection tolerance {tolerance:g} mm" if tolerance else ""
        if list(self.periodic_dofs) != ([HEADING] if self.upper[HEADING] - self.lower[HEADING] >= WHOLE_TURN else []):
            extra += f", periodic DOFs {list(self.periodic_dofs)}"
        return f"BodyModel(31 DOF, 10 limbs, standing height about {height:.0f} mm{extra})"


def read_poses(path) -> np.ndarray:
    """poses.txt (tracker output) or InitialPose.txt: one line of 31 numbers per frame -> (T, 31)."""
    values = read_numbers(path)
    if len(values) == 0 or len(values) % N_DOF:
        raise FormatError(path, f"expected a multiple of 31 numbers (31 per pose), found {len(values)}")
    return values.reshape(-1, N_DOF)


def write_poses(path, poses) -> None:
    """Write poses (T, 31) or one pose (31,) one line per pose, as poses.txt / InitialPose.txt."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    if poses.shape[1] != N_DOF or not np.all(np.isfinite(poses)):
        raise ValueError(f"poses: expected finite values of shape (T, 31), got {poses.shape}")
    write_atomically(path, format_rows(poses))
