"""`make demo`: for now, show what is installed (the paper reproduction replaces this)."""
import os
import pathlib

for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
    for pkg in ("grasp_quality_msgs", "grasp_quality_node", "hand_description"):
        share = pathlib.Path(prefix, "share", pkg)
        if share.is_dir():
            print(f"{pkg:20s} {share}")
