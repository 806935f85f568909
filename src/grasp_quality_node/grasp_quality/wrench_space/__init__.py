"""The grasp wrench space: contact wrenches, the hull and its quality measures, slices."""
