"""Block Jacobi with ICC(k) blocks (k = 0, 1) in compiled loops (``ic_compiled``): a petsc4py
Python PC.

PETSc's block Jacobi with ICC(k) factors each rank's diagonal block anew whenever the flow
matrix changes, every step of a fractured run, and its numeric phase and triangular solves
are general sparse code (docs/performance.md). This PC is the same preconditioner: the
incomplete Cholesky factor L D L^T of level k of the rank's diagonal block (the pattern made
once a pattern of the block's), made in ic_kernel.c's loops from the block's own arrays (read in place) and
applied by its forward and backward solves (both by the rows of L^T). Where a pivot is not positive the factor is made
again of the block with its diagonal raised by a factor 1 + shift (shift 1e-6, 1e-5, ...), as
PETSc's positive-definite shift does; ``shifts`` counts those.
"""

import ctypes
import sysconfig
from pathlib import Path

import numpy as np
from petsc4py import PETSc

from pdflow import native
from pdflow.errors import InstabilityError
from pdflow.native import address as _address

from . import python_pc
from .solver_options import DEFAULTS, PREFIX, option

LIBRARY_PATH = Path(__file__).with_name("_ic_kernel" + sysconfig.get_config_var("EXT_SUFFIX"))
SOURCE_PATH = Path(__file__).with_name("ic_kernel.c")

_n, _p, _d = ctypes.c_ssize_t, ctypes.c_void_p, ctypes.c_double
SIGNATURES = {
    "ic_pattern": (_n, [_n, _p, _p, _n, _n] + [_p] * 5),
    "ic_pairs": (_n, [_n, _p, _p, _n] + [_p] * 4),
    "ic_factor": (_n, [_n] + [_p] * 8 + [_d] + [_p] * 3),
    "ic_transpose": (None, [_n] + [_p] * 3),
    "ic_solve": (None, [_n] + [_p] * 6),
}

# The options under which this PC is PETSc's block Jacobi, one ICC(k) block a rank.
COMPILED_AS = {"pc_type": "bjacobi", "sub_pc_type": "icc"}
LEVELS = ("0", "1")
FIRST_SHIFT, LAST_SHIFT = 1e-6, 1.0

PETSC_SIGNATURES = {"MatSeqAIJGetArrayRead": [_p, ctypes.POINTER(_p)],
                    "MatSeqAIJRestoreArrayRead": [_p, ctypes.POINTER(_p)],
                    "MatGetNonzeroState": [_p, ctypes.POINTER(ctypes.c_int64)]}


def petsc_functions():
    """PETSc's own functions the blocks read through (the block's values in place, its
    pattern's state), found through petsc4py's module, whose dependencies dlsym searches;
    (library, None) or (None, why not)."""
    try:
        library = ctypes.CDLL(PETSc.__file__)
        for name, argtypes in PETSC_SIGNATURES.items():
            getattr(library, name).argtypes = argtypes
    except (OSError, AttributeError) as error:
        return None, f"compiled block IC: PETSc's functions not found through petsc4py ({error})"
    return library, None


_PETSC, _WHY_NOT = petsc_functions()
NATIVE = native.load("compiled block IC", LIBRARY_PATH, SOURCE_PATH, "ic", SIGNATURES)
if _PETSC is None:
    NATIVE = native.NativeLibrary(NATIVE.name, None, _WHY_NOT)
LIBRARY = NATIVE.library


class FactorError(InstabilityError):
    """No shift up to LAST_SHIFT gives positive pivots: the matrix is not positive definite."""

    kind = "flow-solver"


def compiled(pc_type):
    """Whether the compiled blocks run for the options in the database: the library at hand,
    ``ic_compiled`` on, and the options asking for one ICC(0) or ICC(1) block a rank."""
    if LIBRARY is None or not option("ic_compiled", DEFAULTS["ic_compiled"]):
        return False
    database = PETSc.Options(PREFIX)
    given = {"pc_type": pc_type,
             "sub_pc_type": database.getString("sub_pc_type", DEFAULTS["sub_pc_type"])}
    return (given == COMPILED_AS and levels() in LEVELS
            and not database.hasName("pc_bjacobi_blocks"))


def levels():
    """The blocks' level of fill as the options database holds it."""
    return PETSc.Options(PREFIX).getString("sub_pc_factor_levels",
                                           str(DEFAULTS["sub_pc_factor_levels"]))


def install(pc):
    """Make ``pc`` the compiled block IC (python_pc.install); returns its context, which the
    caller releases."""
    blocks = BlockIC()
    python_pc.install(pc, blocks, PREFIX + "ic_")
    return blocks


class BlockIC:
    """The Python-PC context: ``setUp`` factors the rank's diagonal block of the PC's matrix,
    ``apply`` solves with the factor (no collective: the blocks are independent)."""

    def __init__(self):
        self.levels = int(levels())
        self.shifts = 0
        self._state = None

    def setUp(self, pc):
        matrix = pc.getOperators()[1]
        block = matrix.getDiagonalBlock() if matrix.getComm().getSize() > 1 else matrix
        state = ctypes.c_int64()
        _PETSC.MatGetNonzeroState(block.handle, ctypes.byref(state))
        if (block.handle, state.value) != self._state:    # (a new matrix may count alike)
            self._take_pattern(block)
            self._state = (block.handle, state.value)
        values = _p()
        _PETSC.MatSeqAIJGetArrayRead(block.handle, ctypes.byref(values))
        try:
            self._factor(values.value)
        finally:
            _PETSC.MatSeqAIJRestoreArrayRead(block.handle, ctypes.byref(values))

    def forget_pattern(self):
        """Take the pattern again at the next set-up (the owner made its matrix anew: a
        new matrix's handle and nonzero state may repeat a freed one's)."""
        self._state = None

    def _take_pattern(self, block):
        """What a pattern of the block fixes: L's pattern, the numeric phase's pairs, L^T."""
        ptr, col = (np.asarray(a, dtype=np.intc) for a in block.getRowIJ())
        self.n = n = len(ptr) - 1
        self.where = np.full(n, -1, np.intc)
        count = self._lower_pattern(ptr, col)
        self.lval, self.ld = np.zeros(max(count, 1)), np.zeros(max(count, 1))
        self.dinv = np.zeros(n)
        self._list_pairs(count)
        self._take_transpose(count)

    def _lower_pattern(self, ptr, col):
        """L's pattern of level ``levels`` (lptr, lcol), where each entry is in A (amap) and
        the diagonals (dpos); returns L's entry count."""
        n = self.n
        self.lptr, self.dpos = np.zeros(n + 1, np.intc), np.zeros(n, np.intc)

        def attempt(room):
            self.lcol, self.amap = np.zeros(room, np.intc), np.zeros(room, np.intc)
            count = LIBRARY.ic_pattern(n, _address(ptr), _address(col), self.levels, room,
                                       _address(self.lptr), _address(self.lcol),
                                       _address(self.amap), _address(self.dpos),
                                       _address(self.where))
            return None if count == -(n + 1) else count
        count = self._in_room(len(col) * (1 + self.levels), attempt)
        if count < 0:
            raise ValueError(f"block IC: row {-count - 1} of the diagonal block has no "
                             "diagonal entry")
        return count

    def _list_pairs(self, count):
        """The numeric phase's index pairs of each L entry (pstart, pat, pf)."""
        self.pstart = np.zeros(count + 1, np.intc)

        def attempt(room):
            self.pat, self.pf = np.zeros(room, np.intc), np.zeros(room, np.intc)
            pairs = LIBRARY.ic_pairs(self.n, _address(self.lptr), _address(self.lcol), room,
                                     _address(self.pstart), _address(self.pat),
                                     _address(self.pf), _address(self.where))
            return None if pairs < 0 else pairs
        self._in_room(4 * count, attempt)

    def _in_room(self, room, attempt):
        """attempt(room) with room doubled until its arrays hold the result (not None);
        a loop cut short leaves ``where`` mid-row, so it is reset before the next."""
        while (result := attempt(room)) is None:
            self.where.fill(-1)
            room *= 2
        return result

    def _take_transpose(self, count):
        """L^T's CSR (uptr, ucol) and the L entry of each of its entries (perm)."""
        rows = np.repeat(np.arange(self.n, dtype=np.intc), np.diff(self.lptr))
        self.perm = np.argsort(self.lcol[:count], kind="stable").astype(np.intc)
        self.ucol = rows[self.perm]
        self.uptr = np.zeros(self.n + 1, np.intc)
        np.cumsum(np.bincount(self.lcol[:count], minlength=self.n), out=self.uptr[1:])
        self.uval = np.zeros(max(count, 1))
        # (addresses once a pattern: numpy's ctypes attribute costs microseconds a call)
        self._solve_args = (self.n, *(_address(a) for a in (
            self.uptr, self.ucol, self.uval, self.dinv)))

    def _factor(self, values):
        shift = 0.0
        while True:
            bad = LIBRARY.ic_factor(self.n, values, _address(self.lptr), _address(self.lcol),
                                    _address(self.amap), _address(self.dpos),
                                    _address(self.pstart), _address(self.pat),
                                    _address(self.pf), shift, _address(self.lval),
                                    _address(self.ld), _address(self.dinv))
            if not bad:
                LIBRARY.ic_transpose(len(self.perm), _address(self.perm), _address(self.lval),
                                     _address(self.uval))
                return
            shift = FIRST_SHIFT if shift == 0.0 else 10.0 * shift
            if shift > LAST_SHIFT:
                raise FactorError(
                    f"flow preconditioner (block IC({self.levels})): pivot of row {bad - 1} not positive "
                    f"with the diagonal raised by {LAST_SHIFT:g} of itself: the flow matrix "
                    "is not positive definite", facts={"row": int(bad - 1)})
            self.shifts += 1

    def apply(self, pc, b, y):
        """y = (L D L^T)^-1 b on this rank's rows."""
        rhs = b.getArray(readonly=True)
        with y as out:
            LIBRARY.ic_solve(*self._solve_args, _address(rhs), _address(out))

    def release(self):
        """Take the PC off (not named destroy: petsc4py would call that with the PC as it
        destroys it)."""
        python_pc.release(self)
