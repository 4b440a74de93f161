"""Triangle meshes as shapes: reading, repair, a distance grid and exact plane sections."""

from frep.mesh.shape import FORMATS, MeshError, MeshRepair, MeshShape, from_trimesh, load_mesh

__all__ = ["FORMATS", "MeshError", "MeshRepair", "MeshShape", "from_trimesh", "load_mesh"]
