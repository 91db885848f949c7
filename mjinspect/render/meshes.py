"""Simplifying a model's meshes for the web: a triangle budget shared among them, and quadric
decimation (trimesh's ``simplify_quadric_decimation``, through ``fast-simplification``).

Robot models ship CAD meshes tessellated far finer than a page-sized 3D view can show: Franka
Kitchen's 43 meshes hold 141,622 triangles, Meta-World's Sawyer 67,000. `face_targets` shares a
budget among the meshes in proportion to their triangle counts (a mesh already below ``floor``
keeps all of its triangles); `simplify` decimates one mesh to its share, collapsing the edges whose
removal moves the surface least, so silhouettes and bounding boxes survive.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["face_targets", "simplify"]


def face_targets(face_counts: Sequence[int], budget: int, *, floor: int = 500) -> list[int]:
    """Triangles to keep of each mesh so that they add up to about ``budget``.

    Every mesh keeps the same fraction of its triangles, but no fewer than ``floor`` (or all it
    has, when that is fewer): a mesh of a few hundred triangles is already drawn coarsely, and
    decimating it further breaks its shape (a table top loses its rim) for few bytes. Meshes
    within the budget altogether are kept whole.

    Args:
        face_counts: triangles of each mesh, each mesh once.
        budget: triangles for all of them together.
        floor: the fewest triangles a simplified mesh keeps.

    Returns:
        One target per mesh, each at most its count.
    """
    if sum(face_counts) <= budget:
        return list(face_counts)
    # Meshes whose proportional share falls below the floor keep the floor (or all they have);
    # the others share what is left, in proportion: repeated until no more fall below it.
    held: set[int] = set()
    while True:
        rest = max(0, budget - sum(min(face_counts[i], floor) for i in held))
        free = sum(n for i, n in enumerate(face_counts) if i not in held)
        # n * rest // free: the proportional share in whole triangles, without rounding error
        below = {i for i, n in enumerate(face_counts) if i not in held and n * rest < floor * free}
        if not below:
            break
        held |= below
    return [
        min(n, floor) if i in held else min(n, n * rest // free) for i, n in enumerate(face_counts)
    ]


def simplify(vertices: np.ndarray, faces: np.ndarray, target: int) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (n x 3), faces (m x 3))`` of the mesh decimated to about ``target`` triangles.

    The mesh is returned as it is when it has no more than ``target`` triangles, or when
    decimation leaves too little of it (fewer than 4 triangles) to be a solid.
    """
    import trimesh

    if len(faces) <= target:
        return vertices, faces
    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    reduced = mesh.simplify_quadric_decimation(face_count=int(target))
    if len(reduced.faces) < 4:
        return vertices, faces
    return np.asarray(reduced.vertices, dtype=float), np.asarray(reduced.faces, dtype=np.int64)
