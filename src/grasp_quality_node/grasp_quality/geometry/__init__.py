"""Geometry helpers: planar polygons, segments and triangles (no grasp notions)."""
