"""The human model's URDF with collision shapes: example-robot-data's ``human.urdf``, meshes decimated.

The Gepetto team's ``human_description`` (example-robot-data, BSD-2-Clause) has visual meshes
only. :func:`human_urdf` writes a copy whose collision shapes are its visual meshes (PyBullet
uses their convex hulls), each reduced by quadric decimation, once per machine into the
system's temporary directory.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from pathlib import Path

from kinesym.errors import SimulationError
from kinesym.sim.robot_spec import example_robot_data_share

#: Triangles per body-part mesh after decimation.
MESH_TRIANGLES = 800

_URDF_CACHE: dict[str, Path] = {}


def human_urdf() -> Path:
    """A copy of ``human.urdf`` whose collision shapes are its (decimated) visual meshes.

    Written once into the system's temporary directory (shared by processes, renamed into
    place atomically) and reused.
    """
    if "path" in _URDF_CACHE and _URDF_CACHE["path"].exists():
        return _URDF_CACHE["path"]
    shared = Path(tempfile.gettempdir()) / f"kinesym-human-v1-{MESH_TRIANGLES}" / "human.urdf"
    if shared.exists():
        _URDF_CACHE["path"] = shared
        return shared
    share = example_robot_data_share()
    src = share / "example-robot-data" / "robots" / "human_description" / "robots" / "human.urdf"
    if not src.exists():
        raise SimulationError(f"the human model is missing: {src} (install example-robot-data)")
    text = src.read_text()

    def with_collision(match: re.Match[str]) -> str:
        visual = match.group(0)
        collision = re.sub(r"<material[^>]*/>", "", visual).replace("<visual>", "<collision>")
        return visual + "\n" + collision.replace("</visual>", "</collision>")

    text = re.sub(r"<visual>.*?</visual>", with_collision, text, flags=re.S)
    text = text.replace("package://", f"{share}/")
    folder = Path(tempfile.mkdtemp(prefix="kinesym-human-", dir=shared.parent.parent))
    for mesh in sorted(set(re.findall(r'filename="([^"]+\.STL)"', text))):
        decimated = _decimated(Path(mesh), folder)
        text = text.replace(f'"{mesh}"', f'"{shared.parent / decimated.name}"')
    (folder / "human.urdf").write_text(text)
    try:
        os.rename(folder, shared.parent)  # atomic: another process may have won the race
    except OSError:
        shutil.rmtree(folder, ignore_errors=True)
    _URDF_CACHE["path"] = shared
    return shared


def _decimated(mesh: Path, folder: Path) -> Path:
    """``mesh`` reduced to at most :data:`MESH_TRIANGLES` triangles (quadric decimation, Open3D), as OBJ.

    The model's meshes have 2 300–8 800 triangles each (72 000 in all), which made the
    TinyRenderer camera ~40 % slower; at this size the silhouettes are unchanged at camera
    resolution and the collision hulls are the same to a millimetre.
    """
    import open3d as o3d

    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    m = o3d.io.read_triangle_mesh(str(mesh))
    if len(m.triangles) > MESH_TRIANGLES:
        m = m.simplify_quadric_decimation(target_number_of_triangles=MESH_TRIANGLES)
    m.compute_vertex_normals()
    out = folder / (mesh.stem + ".obj")
    o3d.io.write_triangle_mesh(str(out), m, write_triangle_uvs=False)
    return out
