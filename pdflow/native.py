"""pdflow's optional compiled libraries: one loader, one answer to "can it be used, and if
not, why".

setup.py builds each library from one plain C file (``kernel()`` there) and compiles the
SHA-256 of that file into it, read back by ``<prefix>_source_sha256()``. ``load`` opens the
library with ctypes, refuses it when it was built from another version of the source, and
declares the argument and result types of its functions. A library that is missing or stale
is not an error: the caller runs its numpy version, and ``NativeLibrary.reason`` says why
and how to rebuild (``python -m pdflow doctor`` prints it). ``compile_library`` builds one
the same way outside setup.py, for the tests and benchmarks that compare builds.
"""

import ctypes
import hashlib
import json
import os
import shlex
import subprocess
import sysconfig
from dataclasses import dataclass
from typing import Optional

REBUILD = ("run `pip install --no-build-isolation --no-deps -e .` to build it "
           "(a C compiler is needed)")


@dataclass(frozen=True)
class NativeLibrary:
    """A loaded library (``library``, reason None) or the reason it is not (library None)."""

    name: str
    library: Optional[ctypes.CDLL]
    reason: Optional[str]

    @property
    def available(self):
        return self.library is not None


def address(array, offset=0):
    """The address of a numpy array's entry ``offset``, for a ctypes call."""
    return array.ctypes.data + array.itemsize * offset


def built_from(library, prefix):
    """The SHA-256 of the C source the library was compiled from ('' if it does not say:
    not one of pdflow's libraries)."""
    function = getattr(library, f"{prefix}_source_sha256", None)
    if function is None:
        return ""
    function.restype = ctypes.c_char_p
    return function().decode()


def load(name, library_path, source_path, prefix, signatures):
    """The library at ``library_path`` built from ``source_path`` (a Path), its functions
    typed by ``signatures`` ({function: (restype, argtypes)}); ``prefix`` is that of its C
    functions ("pd" for pd_source_sha256), ``name`` (e.g. "compiled OSB kernel") heads the
    reason when it cannot be used.

    Stale means built from another version of the source, when the source is at hand (an
    editable install or a source tree): calling it could pass arguments the C code no longer
    takes. An installed package carries no source and its library is its own.
    """
    try:
        library = ctypes.CDLL(str(library_path))
    except OSError as error:
        return NativeLibrary(name, None, f"{name} not loadable ({error}); {REBUILD}")
    if source_path.exists() and \
            built_from(library, prefix) != hashlib.sha256(source_path.read_bytes()).hexdigest():
        return NativeLibrary(name, None, f"{name} {library_path} is stale: {source_path.name} "
                                         f"changed since it was built; {REBUILD}")
    for function, (restype, argtypes) in signatures.items():
        symbol = getattr(library, function)
        symbol.restype, symbol.argtypes = restype, argtypes
    return NativeLibrary(name, library, None)


def compile_library(source_path, library_path, flags, prefix):
    """Build ``library_path`` from the C file ``source_path`` as setup.py's ``kernel()`` does
    (its SHA-256 and ``flags`` compiled in, so that ``load`` takes it), with the system C
    compiler ($CC, else Python's) and ``flags``. Raises subprocess.CalledProcessError, whose
    ``stderr`` holds the compiler's messages."""
    compiler = shlex.split(os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc")
    digest = hashlib.sha256(source_path.read_bytes()).hexdigest()
    macros = [f"-D{prefix.upper()}_SOURCE_SHA256={json.dumps(digest)}",
              f"-D{prefix.upper()}_BUILD_FLAGS={json.dumps(' '.join(flags))}"]
    subprocess.run([*compiler, "-shared", "-fPIC", *flags, *macros, "-o", str(library_path),
                    str(source_path), "-lm"], check=True, capture_output=True, text=True)
