"""The compiled OSB kernel (osb_kernel.c) behind the signatures of the reference ``osb``.

Each function takes the arguments of its namesake in pdflow.peridynamics.osb and returns the
same values to round-off, so a caller holds either module and calls it alike. Here the
keyword ``out``, an owned-shaped float64 array to write into, is what lets a time step
allocate nothing. Inputs that are not C-contiguous float64 are converted (a copy); ``bonds``
that a call breaks and ``out`` must be exactly right, since they are written in place. The
library is loaded when this module is imported (pdflow.native); if it is missing or stale
(built from another osb_kernel.c), ``LIBRARY`` is None, ``NATIVE.reason`` says why and every
function raises KernelUnavailable.
"""

import ctypes
import sysconfig
from pathlib import Path

import numpy as np

from pdflow import native

LIBRARY_PATH = Path(__file__).with_name("_osb_kernel" + sysconfig.get_config_var("EXT_SUFFIX"))
SOURCE_PATH = Path(__file__).with_name("osb_kernel.c")


class KernelUnavailable(RuntimeError):
    """The compiled kernel was not built (or is stale); the reference osb still works."""


class Block(ctypes.Structure):
    """pd_block: extent of the ghosted arrays, owned origin and extent."""
    _fields_ = [(name, ctypes.c_ssize_t) for name in ("rows", "cols", "j0", "i0", "ny", "nx")]


class FamilyView(ctypes.Structure):
    """pd_family: pointers into the family's offsets, lengths and factors."""
    _fields_ = [("size", ctypes.c_ssize_t), ("offsets", ctypes.c_void_p),
                ("lengths", ctypes.c_void_p), ("factors", ctypes.c_void_p),
                ("dx", ctypes.c_double)]


_P, _D = ctypes.c_void_p, ctypes.c_double
_BLOCK, _FAMILY = ctypes.POINTER(Block), ctypes.POINTER(FamilyView)
SIGNATURES = {
    "pd_dilatation": (None, [_BLOCK, _FAMILY, _P, _P, _P, _P, _P]),
    "pd_break_bonds": (ctypes.c_int64, [_BLOCK, _FAMILY, _P, _P, _P, _P, _D, _P, _P]),
    "pd_internal_force": (None, [_BLOCK, _FAMILY, _P, _P, _P, _P, _P, _D, _D, _D, _P, _P]),
    "pd_strain_energy_density": (None, [_BLOCK, _FAMILY, _P, _P, _P, _P, _D, _D, _P, _P]),
    "pd_damage": (None, [_BLOCK, _FAMILY, _P, _P, _P, _P]),
    "pd_build_flags": (ctypes.c_char_p, []),
    "pd_instruction_set": (ctypes.c_char_p, []),
}


def load(path=LIBRARY_PATH, source=SOURCE_PATH):
    """The OSB kernel at ``path`` as a native.NativeLibrary (the library, or why not)."""
    return native.load("compiled OSB kernel", path, source, "pd", SIGNATURES)


NATIVE = load()
LIBRARY = NATIVE.library


def library():
    if LIBRARY is None:
        raise KernelUnavailable(NATIVE.reason)
    return LIBRARY


def build_flags():
    """The compile flags of the loaded library (benchmarks print them)."""
    return library().pd_build_flags().decode()


def instruction_set():
    """The code path the loaded library runs on this CPU: "avx512f" or "avx2" (a clone
    chosen at load time, osb_kernel.c), or "baseline" (the build's flags alone)."""
    return library().pd_instruction_set().decode()


# ---- argument checks: C reads raw memory, so shapes and bounds are checked here ----------

def readable(array, dtype=np.float64):
    """A C-contiguous array of dtype: the array itself when it already is one."""
    return np.ascontiguousarray(array, dtype=dtype)


def pointer(array):
    return None if array is None else array.ctypes.data


def block_of(ghosted_shape, owned, family):
    """pd_block of the owned slices, checking that every neighbour offset stays in the array."""
    sj, si = owned
    if sj.step not in (None, 1) or si.step not in (None, 1):
        raise ValueError("owned slices must have unit step")
    ny_g, nx_g = ghosted_shape[:2]
    j0, j1, _ = sj.indices(ny_g)
    i0, i1, _ = si.indices(nx_g)
    reach_i, reach_j = np.abs(family.offsets).max(axis=0)
    if j0 < reach_j or j1 + reach_j > ny_g or i0 < reach_i or i1 + reach_i > nx_g:
        raise ValueError(f"owned block {owned} of a {ghosted_shape[:2]} array leaves less "
                         f"than the family's reach ({reach_i}, {reach_j}) of ghost points")
    return Block(ny_g, nx_g, j0, i0, j1 - j0, i1 - i0)


def family_view(family):
    """pd_family of a Family, and the arrays it points into (to keep alive during the call)."""
    arrays = (readable(family.offsets, np.int64), readable(family.lengths),
              readable(family.factors))
    view = FamilyView(len(arrays[0]), *(a.ctypes.data for a in arrays), float(family.dx))
    return view, arrays


def check_shape(name, array, shape):
    if array.shape != tuple(shape):
        raise ValueError(f"{name} has shape {array.shape}, expected {tuple(shape)}")
    return array


def ghosted(name, array, vol):
    return None if array is None else check_shape(name, readable(array), vol.shape)


def owned_input(name, array, block):
    return check_shape(name, readable(array), (block.ny, block.nx))


def bond_flags(bonds, block, family, writable=False):
    """The (K, ny, nx) uint8 flags; in place (no conversion) when the call breaks bonds."""
    if bonds is None:
        return None
    shape = (family.size, block.ny, block.nx)
    if writable:
        if bonds.dtype != np.uint8 or not bonds.flags.c_contiguous or not bonds.flags.writeable:
            raise ValueError("bonds broken in place must be a writable C-contiguous uint8 array")
        return check_shape("bonds", bonds, shape)
    return check_shape("bonds", readable(bonds, np.uint8), shape)


def output(name, array, shape):
    """An array the kernel writes, checked, or a new one: the allocating convenience form."""
    if array is None:
        return np.empty(shape)
    if array.dtype != np.float64 or not array.flags.c_contiguous or not array.flags.writeable:
        raise ValueError(f"{name} must be a writable C-contiguous float64 array")
    return check_shape(name, array, shape)


def geometry(u, vol, family, owned):
    """Checked u and vol and the C views of block and family."""
    vol = readable(vol)
    u = check_shape("u", readable(u), vol.shape + (2,))
    block = block_of(vol.shape, owned, family)
    view, keep = family_view(family)
    return u, vol, block, view, keep


# ---- the kernel, with the reference's signatures ---------------------------------------------

def dilatation(u, vol, m, family, owned, bonds=None, *, out=None):
    """theta = (2/m) sum_j w |xi| e V_j (Eq. 2.6) at the owned points, as osb.dilatation."""
    lib = library()
    u, vol, block, view, _keep = geometry(u, vol, family, owned)
    m = owned_input("m", m, block)
    flags = bond_flags(bonds, block, family)
    theta = output("out", out, (block.ny, block.nx))
    lib.pd_dilatation(block, view, pointer(u), pointer(vol), pointer(m), pointer(flags),
                      pointer(theta))
    return theta


def break_bonds(u, vol, family, owned, bonds, critical_stretch, breakable=None):
    """Break, in place, the bonds whose stretch reaches s_c, as osb.break_bonds; the count."""
    lib = library()
    u, vol, block, view, _keep = geometry(u, vol, family, owned)
    flags = bond_flags(bonds, block, family, writable=True)
    may = bond_flags(breakable, block, family)
    return int(lib.pd_break_bonds(block, view, pointer(u), pointer(vol), pointer(flags),
                                  pointer(may), float(critical_stretch), None, None))


def break_bonds_and_dilatation(u, vol, m, family, owned, bonds, critical_stretch,
                               breakable=None, *, out=None):
    """(theta, broken): osb.break_bonds then osb.dilatation over the updated bonds, in one
    pass over the bonds (each bond is broken or not before it enters theta)."""
    lib = library()
    u, vol, block, view, _keep = geometry(u, vol, family, owned)
    m = owned_input("m", m, block)
    flags = bond_flags(bonds, block, family, writable=True)
    may = bond_flags(breakable, block, family)
    theta = output("out", out, (block.ny, block.nx))
    broken = lib.pd_break_bonds(block, view, pointer(u), pointer(vol), pointer(flags),
                                pointer(may), float(critical_stretch), pointer(m),
                                pointer(theta))
    return theta, int(broken)


def internal_force(u, vol, theta, inv_m, material, family, owned, pressure=None, alpha=0.0,
                   bonds=None, *, out=None):
    """Force density at the owned points, (ny, nx, 2), as osb.internal_force."""
    lib = library()
    u, vol, block, view, _keep = geometry(u, vol, family, owned)
    theta, inv_m = ghosted("theta", theta, vol), ghosted("inv_m", inv_m, vol)
    pressure = ghosted("pressure", pressure, vol)
    flags = bond_flags(bonds, block, family)
    force = output("out", out, (block.ny, block.nx, 2))
    lib.pd_internal_force(block, view, pointer(u), pointer(vol), pointer(theta),
                          pointer(inv_m), pointer(pressure), material.bulk, material.shear,
                          float(alpha), pointer(flags), pointer(force))
    return force


def strain_energy_density(u, vol, theta_owned, m_owned, material, family, owned, bonds=None,
                          *, out=None):
    """W at the owned points (Eq. 2.5), as osb.strain_energy_density."""
    lib = library()
    u, vol, block, view, _keep = geometry(u, vol, family, owned)
    theta, m = owned_input("theta", theta_owned, block), owned_input("m", m_owned, block)
    flags = bond_flags(bonds, block, family)
    energy = output("out", out, (block.ny, block.nx))
    lib.pd_strain_energy_density(block, view, pointer(u), pointer(vol), pointer(theta),
                                 pointer(m), material.bulk, material.shear, pointer(flags),
                                 pointer(energy))
    return energy


def damage(vol, family, owned, bonds, *, out=None):
    """phi (Eq. 2.26) at the owned points, as osb.damage."""
    lib = library()
    vol = readable(vol)
    block = block_of(vol.shape, owned, family)
    view, _keep = family_view(family)
    flags = bond_flags(bonds, block, family)
    phi = output("out", out, (block.ny, block.nx))
    row_total = np.empty(block.nx)
    lib.pd_damage(block, view, pointer(vol), pointer(flags), pointer(phi), pointer(row_total))
    return phi
