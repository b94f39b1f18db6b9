"""`swarmtrack demo`: the main job on the built-in synthetic default."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def add_parser(sub):
    p = sub.add_parser("demo", help="run the main job on the built-in synthetic default",
                       description="Run the main job on the built-in synthetic default and write its results.")
    p.add_argument("--out", default="demo-out", help="output folder (default: demo-out)")
    return p


def run(args):
    import swarmtrack as st

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    body = st.BodyModel.default()
    pose = body.default_pose()
    markers = body.markers(pose)
    # A camera 4 m in front of the subject, 1.5 m high, looking back at it.
    centre = np.array([4000.0, 0.0, 1500.0])
    z = np.array([0, 0, 1000.0]) - centre
    z /= np.linalg.norm(z)
    x = np.cross(z, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    R = np.stack([x, np.cross(z, x), z])
    cam = st.Camera(fx=800, fy=800, cx=322, cy=244, dist=[-0.2, 0.05, 0, 0, 0], R=R, T=-R @ centre,
                    width=644, height=488)
    uv, front = cam.project(markers)
    result = {"pose": pose.tolist(), "markers_mm": markers.tolist(), "pixels": uv.tolist(),
              "in_front": front.tolist(), "valid": bool(body.is_valid(pose))}
    (out / "demo.json").write_text(json.dumps(result, indent=1))
    print(f"wrote {out / 'demo.json'}: 15 markers of the default pose projected into a 644x488 camera")
    return 0
