"""Rewrite the wheel builder's Python paths in the ROS wheels' CMake exports (idempotent).

The ros-jazzy-* wheels were built under /opt/python/cpXY-cpXY; their
``share/*/cmake/*.cmake`` files name that interpreter's include dir and numpy's include
dir. A rosidl package built against them fails unless both point at this interpreter.
Only files that still contain the foreign path are rewritten, so a second run touches nothing.
"""
from __future__ import annotations

import glob
import os
import re
import sys
import sysconfig

import numpy


def main(prefix: str) -> int:
    py_include = sysconfig.get_paths()["include"]
    np_include = numpy.get_include()
    # Order matters: the numpy path contains the interpreter prefix.
    patterns = [
        (re.compile(r"/opt/python/cp\d+-cp\d+/lib/python3\.\d+/site-packages/numpy/_core/include"), np_include),
        (re.compile(r"/opt/python/cp\d+-cp\d+/include/python3\.\d+"), py_include),
    ]
    changed = 0
    for path in glob.glob(os.path.join(prefix, "share", "*", "cmake", "*.cmake")):
        with open(path, encoding="utf-8") as f:
            text = f.read()
        if "/opt/python/cp" not in text:
            continue
        new = text
        for rx, repl in patterns:
            new = rx.sub(repl.replace("\\", "/"), new)
        if new != text:
            tmp = path + ".tmp"
            with open(tmp, "w", encoding="utf-8") as f:
                f.write(new)
            os.replace(tmp, path)
            changed += 1
    print(f"setup: CMake fix-up: {changed} file(s) rewritten" if changed else "setup: CMake fix-up: nothing to do")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else sys.prefix))
