"""Open3D 0.16's RaycastingScene.compute_signed_distance, with working rays.

Debian's python3-open3d 0.16.1 casts its rays with mask 0 against a Debian Embree built with ray
masks, so in a plain process every ray misses and every sign is +
(tests/reference/embree_ray_mask_shim.cpp). signed_distance() then runs Open3D in a child process
with the shim preloaded (built as <build>/embree_ray_mask_shim.so), which Open3D itself needs no
change for: its own closest-point search and its own sign (the parity of the hits along one ray
in direction (1, 1, 1)).

As a script (the child): python3 open3d_signed_distance.py IN.npz OUT.npz, IN holding vertices,
faces and points, OUT getting signed_distance and rays_work.
"""
import os
import pathlib
import subprocess
import sys
import tempfile

import numpy as np

SHIM_NAME = "embree_ray_mask_shim.so"


class Unavailable(RuntimeError):
    """Open3D's rays cannot be made to work here (the reason is the message)."""


def scene(vertices, faces):
    import open3d as o3d
    s = o3d.t.geometry.RaycastingScene()
    s.add_triangles(o3d.core.Tensor(np.ascontiguousarray(vertices, np.float32)),
                    o3d.core.Tensor(np.ascontiguousarray(faces, np.uint32)))
    return s


def rays_work():
    """True when a ray from a unit box's centre leaves through a side in this process."""
    import open3d as o3d
    v = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)], np.float32)
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], np.uint32)
    ray = o3d.core.Tensor(np.array([[0, 0, 0, 1, 0.1, 0.05]], np.float32))
    return bool(np.isfinite(scene(v, f).cast_rays(ray)["t_hit"].numpy()[0]))


def shim_path(build_dir):
    return pathlib.Path(build_dir) / SHIM_NAME


def signed_distance(vertices, faces, points, build_dir):
    """Open3D's signed distances of points (float32 (P, 3)) to the mesh. Raises Unavailable."""
    import open3d as o3d
    if rays_work():
        return scene(vertices, faces).compute_signed_distance(o3d.core.Tensor(np.ascontiguousarray(points, np.float32))).numpy()
    shim = shim_path(build_dir)
    if not shim.exists():
        raise Unavailable(f"this open3d misses every ray and {shim} (the ray-mask fix) is not built")
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = pathlib.Path(tmp) / "in.npz", pathlib.Path(tmp) / "out.npz"
        np.savez(src, vertices=vertices, faces=faces, points=points)
        env = dict(os.environ, LD_PRELOAD=str(shim))
        run = subprocess.run([sys.executable, __file__, str(src), str(dst)], env=env, capture_output=True, text=True)
        if run.returncode != 0:
            raise Unavailable(f"open3d child process failed ({run.returncode}): {run.stderr.strip()[-400:]}")
        out = np.load(dst)
        if not bool(out["rays_work"]):
            raise Unavailable(f"open3d still misses every ray with {shim} preloaded")
        return out["signed_distance"]


def main(argv):
    import open3d as o3d
    data = np.load(argv[1])
    sd = scene(data["vertices"], data["faces"]).compute_signed_distance(
        o3d.core.Tensor(np.ascontiguousarray(data["points"], np.float32))).numpy()
    np.savez(argv[2], signed_distance=sd, rays_work=rays_work())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
