"""Moved to `grasp_quality.geometry.features` (the object model builds them at load)."""

from grasp_quality.geometry.features import COPLANAR_ANGLE, MeshFeatures, mesh_features

__all__ = ["COPLANAR_ANGLE", "MeshFeatures", "mesh_features"]
