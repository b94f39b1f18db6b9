"""Calibrated cameras: the C++ plumb-bob model plus the Bouguet .cal file format."""
from __future__ import annotations

import numpy as np

from swarmtrack import _core
from swarmtrack.errors import FormatError
from swarmtrack.textfiles import read_numbers, write_atomically

# Tolerance (radians) between the rotation vector omc of a 25-number file and its R.
OMC_TOLERANCE = 1e-3


def rodrigues(R) -> np.ndarray:
    """Rotation matrix -> rotation vector (axis times angle)."""
    import cv2
    return cv2.Rodrigues(np.asarray(R, dtype=float))[0].ravel()


class Camera(_core.Camera):
    """Bouguet/OpenCV plumb-bob camera: x_cam = R x_world + T (mm), distortion k1 k2 p1 p2 k3, skew alpha.

    `project(points)` maps (n, 3) world points to ((n, 2) pixels, (n,) in-front flags).
    """

    @classmethod
    def from_cal(cls, path, width=0, height=0) -> "Camera":
        """Read a .cal file: 22 numbers (HumanEva) or 25 (Brown/PARSEC, with the rotation vector omc)."""
        v = read_numbers(path)
        if len(v) not in (22, 25):
            raise FormatError(path, f"expected 22 (HumanEva) or 25 (Brown) numbers, found {len(v)}")
        R = v[10:19].reshape(3, 3)
        try:
            cam = cls(fx=v[0], fy=v[1], cx=v[2], cy=v[3], alpha=v[4], dist=v[5:10], R=R, T=v[19:22],
                      width=width, height=height)
        except ValueError as exc:
            raise FormatError(path, str(exc).removeprefix("camera: ")) from None
        if len(v) == 25:
            # Compare rotations, not vectors: omc and R agree when R_omc^T R is the identity.
            import cv2
            R_omc = cv2.Rodrigues(v[22:25].reshape(3, 1))[0]
            angle = np.linalg.norm(rodrigues(R_omc.T @ R))
            if angle > OMC_TOLERANCE:
                raise FormatError(path, f"rotation vector omc disagrees with R by {angle:.3g} rad")
        return cam

    def to_cal(self, path, with_omc=False) -> None:
        """Write a .cal file: 22 numbers, or 25 with the rotation vector omc (Brown/PARSEC form)."""
        fmt = lambda xs: " ".join(repr(float(x)) for x in xs)  # noqa: E731 - round-trips float64
        lines = [fmt([self.fx, self.fy]), fmt([self.cx, self.cy]), fmt([self.alpha]), fmt(self.dist)]
        lines += [fmt(row) for row in self.R] + [fmt(self.T)]
        if with_omc:
            lines.append(fmt(rodrigues(self.R)))
        write_atomically(path, "\n".join(lines) + "\n")

    def with_size(self, width, height) -> "Camera":
        """The same camera with a known image size."""
        return Camera(fx=self.fx, fy=self.fy, cx=self.cx, cy=self.cy, alpha=self.alpha, dist=self.dist,
                      R=self.R, T=self.T, width=width, height=height)

    def __eq__(self, other):
        if not isinstance(other, _core.Camera):
            return NotImplemented
        a = [self.fx, self.fy, self.cx, self.cy, self.alpha, *self.dist, *self.R.ravel(), *self.T]
        b = [other.fx, other.fy, other.cx, other.cy, other.alpha, *other.dist, *other.R.ravel(), *other.T]
        return a == b and (self.width, self.height) == (other.width, other.height)

    __hash__ = None
