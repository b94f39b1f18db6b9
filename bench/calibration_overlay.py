"""Draw a calibration over a video project's first frames: the floor grid (z = 0, every 500 mm), the world
axes (x red, y green, z blue, 1 m) and every other camera's centre, so that a wrong convention shows.

    python bench/calibration_overlay.py PROJECT --out calibration.png [--scale 0.4]

PROJECT is a Pose2Sim folder (calibration/*.toml or *.qca.txt, videos/). docs/data-formats.md#pose2sim-projects
says what the Pose2Sim demo shows.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np


def _line(img, cam, a, b, colour, width, steps=60):
    pts = np.linspace(a, b, steps)
    uv, front = cam.project(np.ascontiguousarray(pts))
    uv = np.asarray(uv)
    for k in range(steps - 1):
        if front[k] and front[k + 1] and np.abs(uv[k:k + 2]).max() < 1e4:
            cv2.line(img, tuple(int(v) for v in uv[k]), tuple(int(v) for v in uv[k + 1]), colour, width, cv2.LINE_AA)


def draw(project, scale=0.4):
    from swarmtrack.datasets import pose2sim
    from swarmtrack.datasets.video import VideoFile
    root = Path(project)
    named, path = pose2sim.read_calibration(root)
    tiles = []
    for nc, video in pose2sim.pair_videos(named, pose2sim.video_files(root), path):
        src = VideoFile(video)
        cam = pose2sim.fit_to_video(nc, src.width, src.height, video)
        img = src.frame(0)
        for x in np.arange(-3000, 3001, 500.0):
            _line(img, cam, (x, -3000, 0), (x, 3000, 0), (255, 255, 0), 2)
            _line(img, cam, (-3000, x, 0), (3000, x, 0), (255, 255, 0), 2)
        for axis, colour in ((0, (255, 0, 0)), (1, (0, 255, 0)), (2, (0, 0, 255))):
            end = np.zeros(3)
            end[axis] = 1000
            _line(img, cam, np.zeros(3), end, colour, 6)
        for other in named:
            if other is nc:
                continue
            uv, front = cam.project(np.ascontiguousarray(other.camera.centre[None]))
            if front[0] and np.abs(uv).max() < 1e4:
                u, v = (int(round(x)) for x in uv[0])
                cv2.circle(img, (u, v), 30, (255, 0, 255), 5)
                cv2.putText(img, other.name, (u + 35, v + 35), cv2.FONT_HERSHEY_SIMPLEX, 2, (255, 0, 255), 4)
        cv2.putText(img, nc.name, (20, 70), cv2.FONT_HERSHEY_SIMPLEX, 2.5, (255, 255, 255), 5)
        tiles.append(cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA))
    h = max(t.shape[0] for t in tiles)
    tiles = [cv2.copyMakeBorder(t, 0, h - t.shape[0], 0, 0, cv2.BORDER_CONSTANT) for t in tiles]
    return np.concatenate(tiles, axis=1)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("project")
    p.add_argument("--out", required=True)
    p.add_argument("--scale", type=float, default=0.4)
    args = p.parse_args(argv)
    cv2.imwrite(args.out, cv2.cvtColor(draw(args.project, args.scale), cv2.COLOR_RGB2BGR))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
