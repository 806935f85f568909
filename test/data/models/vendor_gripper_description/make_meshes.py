"""Writes the collision meshes of the vendor-style test gripper (hands/vendor_gripper): the hand
body as STL, the left finger as COLLADA (DAE, the format vendor URDFs often ship), the right
finger as OBJ. Run from anywhere: `python make_meshes.py`; the outputs are committed (small)."""

from pathlib import Path

import trimesh

HERE = Path(__file__).resolve().parent / "meshes"


def main() -> None:
    HERE.mkdir(exist_ok=True)
    # hand body, 40 x 100 x 20 mm, top face at z = 0 (mesh in metres, in the link frame)
    body = trimesh.creation.box((0.04, 0.1, 0.02))
    body.apply_translation((0.0, 0.0, -0.01))
    body.export(HERE / "hand.stl")
    # fingers 20 x 10 x 50 mm, inner face on the joint's plane y = 0, from z = 0 up
    left = trimesh.creation.box((0.02, 0.01, 0.05))
    left.apply_translation((0.0, 0.005, 0.025))
    (HERE / "finger_left.dae").write_bytes(trimesh.exchange.dae.export_collada(left))
    right = trimesh.creation.box((0.02, 0.01, 0.05))
    right.apply_translation((0.0, -0.005, 0.025))
    right.export(HERE / "finger_right.obj")


if __name__ == "__main__":
    main()
