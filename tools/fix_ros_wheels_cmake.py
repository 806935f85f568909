"""Point the ROS 2 wheels' exported CMake files at this interpreter's include paths.

The message packages' `share/**/*__rosidl_generator_pyExport.cmake` files name the wheel
builder's `/opt/python/cpXY-cpXY/include/pythonX.Y` and its numpy include directory; building an
interface package against them fails ("includes non-existent path") until they are rewritten.
Usage: python fix_ros_wheels_cmake.py VENV   (idempotent)
"""

import pathlib
import re
import sys
import sysconfig

import numpy


def main(venv):
    include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    py_inc = re.compile(r"/opt/python/cp\d+-cp\d+t?/include/python\d+\.\d+t?")
    np_inc = re.compile(
        r"/opt/python/cp\d+-cp\d+t?/lib/python\d+\.\d+t?/site-packages/numpy/_core/include"
    )
    changed = 0
    for path in pathlib.Path(venv, "share").rglob("*__rosidl_generator_pyExport*.cmake"):
        text = path.read_text()
        new = py_inc.sub(include, np_inc.sub(numpy_include, text))
        if new != text:
            path.write_text(new)
            changed += 1
    print(f"fix_ros_wheels_cmake: rewrote {changed} CMake export files")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else sys.prefix)
