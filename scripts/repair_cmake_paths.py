"""Rewrite build-machine paths that the ROS wheels leave in their CMake config files.

The wheels were built in a manylinux container, so `<venv>/share/*/cmake/*.cmake` name its Python
include directory (`/opt/python/cpXY-cpXY/include/pythonX.Y`) and numpy's include directory. CMake
then fails to configure any rosidl package. This points them at this interpreter's directories.
Idempotent: a second run changes nothing.
"""

import glob
import os
import re
import sys
import sysconfig

import numpy


def main(venv: str) -> int:
    py_include = sysconfig.get_paths()['include']
    np_include = numpy.get_include()
    numpy_pat = re.compile(r'/opt/python/[^;"\s]*?/site-packages/numpy/_core/include')
    python_pat = re.compile(r'/opt/python/cp\d+-cp\d+t?/include/python3\.\d+t?')
    changed = 0
    for path in glob.glob(os.path.join(venv, 'share', '*', 'cmake', '*.cmake')):
        with open(path, encoding='utf-8') as f:
            text = f.read()
        if '/opt/python/' not in text:
            continue
        new = numpy_pat.sub(np_include, text)
        new = python_pat.sub(py_include, new)
        if new != text:
            with open(path, 'w', encoding='utf-8') as f:
                f.write(new)
            changed += 1
    print(f'repair_cmake_paths: {changed} files rewritten', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1]))
