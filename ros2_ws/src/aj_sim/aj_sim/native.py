"""The C kernel (dynamics_kernel.c: substep integrator, range sensors): built on first use,
loaded with ctypes.

The kernel is an accelerator, not a second model: it performs the same double-precision
operations in the same order as the Python integrator in dynamics.py, so trajectories are
bit-identical (aj_sim/test/test_native_kernel.py compares both). Where it cannot be built, the
Python integrator runs, with one warning.

Build: `cc -O2 -ffp-contract=off -fno-fast-math -shared -fPIC` into a cache folder, under a name
that carries the hash of the source and of the compiler command, written to a temporary file
and renamed into place, so parallel workers never see a half-written library. The folder is
$AJ_NATIVE_CACHE, else $AJ_ROOT/ros2_ws/build/aj_native (the workspace, set by activate.sh),
else ~/.cache/aj_sim.

AJ_NATIVE=0 turns the kernel off (the Python integrator runs; same results, slower);
AJ_NATIVE=1 makes a failed build an error instead of a warning.
"""

import contextlib
import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile

SOURCE = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'dynamics_kernel.c')
#: Must match AJ_KERNEL_VERSION in the C source (a stale library is never used).
KERNEL_VERSION = 3
CFLAGS = ('-O2', '-ffp-contract=off', '-fno-fast-math', '-shared', '-fPIC')


class NativeError(RuntimeError):
    """The kernel could not be built or loaded."""


class Dyn(ctypes.Structure):
    """Mirror of struct aj_dyn (checked against the C sizeof at load)."""
    _fields_ = [(name, ctypes.c_double) for name in (
        'x', 'y', 'vx', 'vy', 'ax', 'ay', 'v_max', 'restitution', 'contact_speed', 'drag', 'dt')]
    _fields_ += [('reach', ctypes.c_double * 4), ('box', ctypes.c_double * 4),
                 ('goal', ctypes.c_double * 4)]
    _fields_ += [(name, ctypes.c_int) for name in (
        'substeps_per_interval', 'box_here', 'nrects', 'ncand', 'nimpacts', 'max_impacts',
        'resting', 'stalls', 'reached')]
    _fields_ += [('rects', ctypes.POINTER(ctypes.c_double)),
                 ('cand', ctypes.POINTER(ctypes.c_double)),
                 ('impacts', ctypes.POINTER(ctypes.c_double))]


def _cache_dir() -> str:
    if os.environ.get('AJ_NATIVE_CACHE'):
        return os.environ['AJ_NATIVE_CACHE']
    if os.environ.get('AJ_ROOT'):
        return os.path.join(os.environ['AJ_ROOT'], 'ros2_ws', 'build', 'aj_native')
    return os.path.join(os.path.expanduser('~'), '.cache', 'aj_sim')


def _compiler() -> str:
    for name in (os.environ.get('CC'), sysconfig.get_config_var('CC'), 'cc', 'gcc', 'clang'):
        if name:
            exe = shutil.which(name.split()[0])
            if exe:
                return exe
    raise NativeError('no C compiler found (tried $CC, cc, gcc, clang)')


def library_path(cc: str = None) -> str:
    """Where the library built from the current source with this compiler lives."""
    cc = cc or _compiler()
    with open(SOURCE, 'rb') as f:
        digest = hashlib.sha256(f.read())
    digest.update(' '.join((cc,) + CFLAGS).encode())
    digest.update(sysconfig.get_platform().encode())
    return os.path.join(_cache_dir(), f'dynamics_kernel-{digest.hexdigest()[:16]}.so')


def build() -> str:
    """Build the library unless it is there already; return its path."""
    cc = _compiler()
    path = library_path(cc)
    if os.path.exists(path):
        return path
    folder = os.path.dirname(path)
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix='.build-', suffix='.so')
        os.close(fd)
    except OSError as exc:
        raise NativeError(f'cannot write the kernel library in {folder}: {exc}') from None
    try:
        proc = subprocess.run([cc, *CFLAGS, '-o', tmp, SOURCE, '-lm'],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise NativeError(f'{cc} failed on {SOURCE}:\n{proc.stderr.strip()}')
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def _load(path: str):
    lib = ctypes.CDLL(path)
    lib.aj_kernel_version.restype = ctypes.c_int
    lib.aj_sizeof_dyn.restype = ctypes.c_int
    if lib.aj_kernel_version() != KERNEL_VERSION:
        raise NativeError(f'{path}: kernel version {lib.aj_kernel_version()}, '
                          f'expected {KERNEL_VERSION}')
    if lib.aj_sizeof_dyn() != ctypes.sizeof(Dyn):
        raise NativeError(f'{path}: struct aj_dyn is {lib.aj_sizeof_dyn()} bytes, the ctypes '
                          f'mirror {ctypes.sizeof(Dyn)}')
    ptr = ctypes.POINTER(Dyn)
    lib.aj_begin_interval.argtypes = (ptr,)
    lib.aj_begin_interval.restype = None
    lib.aj_advance.argtypes = (ptr, ctypes.c_int)
    lib.aj_advance.restype = ctypes.c_int
    dbl, p_dbl = ctypes.c_double, ctypes.POINTER(ctypes.c_double)
    lib.aj_ranges.argtypes = (p_dbl, ctypes.c_int, dbl, dbl, dbl, dbl, dbl, dbl, ctypes.c_int,
                              p_dbl)
    lib.aj_ranges.restype = None
    return lib


_LIB = None
_TRIED = False
_OFF = False


@contextlib.contextmanager
def disabled():
    """Within this block, new Dynamics and RangeSensor objects run Python (the benchmark's
    baseline)."""
    global _OFF
    before, _OFF = _OFF, True
    try:
        yield
    finally:
        _OFF = before


def kernel():
    """The loaded library, or None where AJ_NATIVE=0 or it cannot be built (one warning)."""
    global _LIB, _TRIED
    if _OFF:
        return None
    if _TRIED:
        return _LIB
    _TRIED = True
    mode = os.environ.get('AJ_NATIVE', '')
    if mode == '0':
        return None
    try:
        _LIB = _load(build())
    except (NativeError, OSError) as exc:
        if mode == '1':
            raise NativeError(f'AJ_NATIVE=1 and the C kernel is unavailable: {exc}') from None
        print(f'aj_sim: warning: the C substep kernel is unavailable, the Python integrator '
              f'runs (same results, slower): {exc}', file=sys.stderr)
    return _LIB


def main(argv=None) -> int:
    """`python -m aj_sim.native`: build the kernel now and print where it is."""
    try:
        print(build())
    except NativeError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
