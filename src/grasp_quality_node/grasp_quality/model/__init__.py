"""The models: shapes, hands (URDF + grasp profile), objects, materials, the registry of installed
ids, configurations."""
