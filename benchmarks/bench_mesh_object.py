"""A grasp on a user's 16k-face mesh object against the same shape as a primitive (issue 16:
a scanned mesh must not make a grasp more than 2x slower than a primitive's).

The built-in tomato soup can (``005_tomato_soup_can``: a rigid hydroelastic SDFormat
cylinder, 66 x 101 mm) against a user catalogue object made by ``objects add`` from a
cylinder mesh of the same size with ``--faces`` triangles (a triangle soup, as scans come,
written in millimetres), with the soup can's own approach. Per yaw: wall time per grasp
(the read, ``full_cycle=False`` as the database sweep runs it), three fingers or not, and
how far the mesh's contacts lie from the primitive's.

    python benchmarks/bench_mesh_object.py                  # 16k faces, 8 yaws
    python benchmarks/bench_mesh_object.py --faces 4000 --yaws 4

Prints a Markdown table (copied into benchmarks/README.md with the machine and date).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

from haptic_drake import catalog
from haptic_drake.config import per_object_approaches
from haptic_drake.contact_types import GraspPose
from haptic_drake.object_catalog import CatalogObject, ObjectCatalog, write_catalog
from haptic_drake.sim.grasp import GraspRunner

PRIMITIVE = "005_tomato_soup_can"


def cylinder_mesh(radius: float, height: float, faces: int) -> trimesh.Trimesh:
    """A closed cylinder with about ``faces`` triangles: ``4 s`` of ``s`` sections,
    subdivided twice (x16), as evenly spread as a scan's."""
    sections = max(8, int(round(faces / 64)))
    mesh = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
    return mesh.subdivide().subdivide()


def make_catalogue(folder: Path, faces: int, resolution: float | None) -> tuple[Path, int]:
    info = catalog.resolve_object(PRIMITIVE)
    radius, height = info.size[0] / 2, info.size[2]
    mesh = cylinder_mesh(radius, height, faces)
    soup = trimesh.Trimesh(vertices=1000.0 * mesh.triangles.reshape(-1, 3),
                           faces=np.arange(3 * len(mesh.faces)).reshape(-1, 3), process=False)
    soup.export(str(folder / "can.stl"))
    approach = per_object_approaches()[PRIMITIVE]  # the catalogue entry keeps the same approach
    entry = CatalogObject(id="mesh_soup_can", mesh="can.stl", units="mm", mass=info.mass,
                          approach=approach, contact_resolution=resolution)
    path = folder / "bench.yaml"
    write_catalog(path, ObjectCatalog(objects=[entry]))
    return path, len(mesh.faces)


def run(object_id: str, yaws: list[float]) -> tuple[list[float], list, GraspRunner]:
    start = time.perf_counter()
    runner = GraspRunner(object_id)
    build = time.perf_counter() - start
    times, outcomes = [], []
    for yaw in yaws:
        outcome = runner.run(GraspPose(yaw_deg=yaw), full_cycle=False)
        times.append(runner.last_wall_time)
        outcomes.append(outcome)
    return [build] + times, outcomes, runner


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--faces", type=int, default=16000, help="triangles of the mesh (default 16000)")
    parser.add_argument("--yaws", type=int, default=8, help="hand yaws over 360 deg (default 8)")
    parser.add_argument("--contact-resolution", type=float, default=None,
                        help="the entry's contact_resolution (m; default: unset, 0: the full mesh)")
    args = parser.parse_args()
    yaws = [360.0 * k / args.yaws for k in range(args.yaws)]
    with tempfile.TemporaryDirectory() as tmp:
        path, faces = make_catalogue(Path(tmp), args.faces, args.contact_resolution)
        catalog.use_catalog(path)
        start = time.perf_counter()
        mesh_info = catalog.resolve_object("mesh_soup_can")  # builds the model
        model_s = time.perf_counter() - start
        from haptic_drake.assets.user_models import mesh_facts

        collision = mesh_facts(mesh_info)["collision_faces"]
        prim_t, prim_o, _ = run(PRIMITIVE, yaws)
        mesh_t, mesh_o, _ = run("mesh_soup_can", yaws)
        catalog.use_catalog(None)
    print(f"{platform.processor() or platform.machine()}, {faces} faces ({collision} for contact), "
          f"model built in {model_s:.2f} s\n")
    print("| yaw (deg) | primitive s | mesh s | ratio | three fingers (prim / mesh) | contact shift, max (mm) |")
    print("|---|---|---|---|---|---|")
    for i, yaw in enumerate(yaws):
        a, b = prim_o[i].contacts, mesh_o[i].contacts
        both = a.valid & b.valid
        shift = (1000 * np.linalg.norm(a.position[both] - b.position[both], axis=1).max()
                 if both.any() else float("nan"))
        print(f"| {yaw:g} | {prim_t[i + 1]:.2f} | {mesh_t[i + 1]:.2f} | "
              f"{mesh_t[i + 1] / prim_t[i + 1]:.2f} | {a.num_valid} / {b.num_valid} | {shift:.2f} |")
    p, m = statistics.median(prim_t[1:]), statistics.median(mesh_t[1:])
    print(f"\nmedian per grasp: primitive {p:.2f} s, mesh {m:.2f} s, ratio {m / p:.2f}; "
          f"diagram build: primitive {prim_t[0]:.2f} s, mesh {mesh_t[0]:.2f} s")


if __name__ == "__main__":
    main()
