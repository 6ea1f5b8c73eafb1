"""Block Jacobi's ICC blocks in compiled loops (``ic_compiled``, pdflow/flow/block_ic.py): the
same preconditioner as PETSc's block Jacobi / ICC(k), to rounding, with its own shift where a
pivot fails; and a run that takes it keeps PETSc's iterations and answer on 1, 2, 3 ranks."""

import numpy as np
import pytest
from petsc4py import PETSc

from conftest import read_history, read_summary
from pdflow.flow import block_ic
from pdflow.flow.solver_options import PREFIX

pytestmark = pytest.mark.skipif(block_ic.LIBRARY is None, reason=str(block_ic.NATIVE.reason))

KGD_1MS = ["grid.dx=0.01", "time.t_end=1e-3", "output.times=[]", "output.history_every=5"]


def q1_flow_matrix(nx, ny, seed=0):
    """A flow system's matrix on nx x ny nodes: lumped storage plus Q1 conductivity blocks of
    random elements' mobility, a crack's row of elements 1e4 times more conductive."""
    rng = np.random.default_rng(seed)
    k = np.array([[4, -1, -2, -1], [-1, 4, -1, -2], [-2, -1, 4, -1], [-1, -2, -1, 4]]) / 6.0
    n = nx * ny
    A = PETSc.Mat().createAIJ([n, n], nnz=9, comm=PETSc.COMM_SELF)
    for j in range(ny - 1):
        for i in range(nx - 1):
            nodes = [j * nx + i, j * nx + i + 1, (j + 1) * nx + i + 1, (j + 1) * nx + i]
            mobility = rng.uniform(0.5, 2.0) * (1e4 if j == ny // 2 else 1.0)
            A.setValues(nodes, nodes, (mobility * k).ravel(), addv=PETSc.InsertMode.ADD_VALUES)
    for r in range(n):
        A.setValue(r, r, rng.uniform(0.05, 0.1), addv=PETSc.InsertMode.ADD_VALUES)
    A.assemble()
    return A


def compiled_pc(A, levels):
    PETSc.Options(PREFIX)["sub_pc_factor_levels"] = str(levels)
    try:
        pc = PETSc.PC().create(comm=PETSc.COMM_SELF)
        blocks = block_ic.install(pc)
    finally:
        PETSc.Options(PREFIX).delValue("sub_pc_factor_levels")
    pc.setOperators(A, A)
    pc.setUp()
    return pc, blocks


def applied(pc, A, b):
    y = A.createVecLeft()
    pc.apply(b, y)
    return y


@pytest.mark.parametrize("levels", [0, 1])
def test_the_compiled_blocks_are_petscs_icc_to_rounding(levels):
    A = q1_flow_matrix(31, 21)
    pc, blocks = compiled_pc(A, levels)
    petsc = PETSc.PC().create(comm=PETSc.COMM_SELF)
    petsc.setType("icc")
    petsc.setFactorLevels(levels)
    petsc.setOperators(A, A)
    b = A.createVecLeft()
    b.setRandom()
    ours, theirs = applied(pc, A, b), applied(petsc, A, b)
    assert (ours - theirs).norm() <= 1e-13 * theirs.norm()
    assert blocks.shifts == 0
    # PETSc's factor holds D and L's pattern: the 9-point stencil's lower neighbours (west,
    # south, south-west, south-east), and at level 1 the fill two nodes west and south-east
    nx, ny = 31, 21
    lower = (nx - 1) * ny + nx * (ny - 1) + 2 * (nx - 1) * (ny - 1)
    assert blocks.lptr[-1] == lower + levels * 2 * (nx - 2) * (ny - 1)
    assert blocks.lptr[-1] + blocks.n == petsc.getFactorMatrix().getInfo()["nz_used"]
    blocks.release()


def dense_ic0(A):
    """IC(0) of a dense symmetric matrix by its definition, (L, d) with A ~ L diag(d) L^T."""
    n = len(A)
    L, d = np.eye(n), np.zeros(n)
    for i in range(n):
        for k in range(i):
            if A[i, k] != 0.0:
                L[i, k] = (A[i, k] - np.sum(L[i, :k] * d[:k] * L[k, :k])) / d[k]
        d[i] = A[i, i] - np.sum(L[i, :i] ** 2 * d[:i])
    return L, d


# symmetric positive definite, yet IC(0) meets a negative pivot at row 4 (its dropped fill)
BREAKS_IC0 = np.array([[1.839, 1.551, 1.103, 0.0, 0.0], [1.551, 5.426, 0.0, 0.587, 1.187],
                       [1.103, 0.0, 1.902, 0.0, -1.532], [0.0, 0.587, 0.0, 0.885, -0.702],
                       [0.0, 1.187, -1.532, -0.702, 2.731]])


def seq_matrix(dense):
    rows, cols = np.nonzero(dense)
    A = PETSc.Mat().createAIJ(dense.shape, nnz=len(dense), comm=PETSc.COMM_SELF)
    for r, c in zip(rows, cols):
        A.setValue(r, c, dense[r, c])
    A.assemble()
    return A


def test_a_failed_pivot_is_shifted_to_ic0_of_the_raised_diagonal():
    assert np.linalg.eigvalsh(BREAKS_IC0).min() > 0.0
    assert dense_ic0(BREAKS_IC0)[1][4] < 0.0
    A = seq_matrix(BREAKS_IC0)
    pc, blocks = compiled_pc(A, 0)
    assert blocks.shifts >= 1
    shift = block_ic.FIRST_SHIFT * 10.0 ** (blocks.shifts - 1)
    raised = BREAKS_IC0 + np.diag(np.diag(BREAKS_IC0)) * shift
    L, d = dense_ic0(raised)
    assert d.min() > 0.0
    b = np.arange(1.0, 6.0)
    y = applied(pc, A, PETSc.Vec().createWithArray(b, comm=PETSc.COMM_SELF)).getArray()
    assert np.allclose(y, np.linalg.solve(L @ np.diag(d) @ L.T, b), rtol=1e-12, atol=0.0)
    blocks.release()


def test_on_a_dense_block_ic0_is_cholesky_and_solves_exactly():
    """No entry is dropped: the apply is A^-1 b (and the numeric phase lists more index pairs
    than its first guess of room, which it then doubles)."""
    rng = np.random.default_rng(4)
    M = rng.normal(size=(16, 16))
    dense = M @ M.T + 16.0 * np.eye(16)
    pc, blocks = compiled_pc(seq_matrix(dense), 0)
    assert blocks.pstart[-1] > 4 * blocks.lptr[-1]
    b = rng.normal(size=16)
    y = applied(pc, seq_matrix(dense), PETSc.Vec().createWithArray(b, comm=PETSc.COMM_SELF))
    assert np.allclose(y.getArray(), np.linalg.solve(dense, b), rtol=1e-12, atol=0.0)
    blocks.release()


def test_an_indefinite_matrix_is_refused_naming_its_row():
    dense = np.diag([2.0, 3.0, -1.0, 2.0]) + np.diag([0.1] * 3, 1) + np.diag([0.1] * 3, -1)
    with pytest.raises(block_ic.FactorError, match=r"block IC\(0\)\): pivot of row 2 not "
                                                   r"positive .* not positive definite"):
        compiled_pc(seq_matrix(dense), 0)


@pytest.mark.parametrize("options, compiled", [
    ({}, True),                                              # pdflow's default, ICC(1)
    ({"sub_pc_factor_levels": "0"}, True),
    ({"sub_pc_factor_levels": "2"}, False),                  # PETSc's: level 2 not compiled
    ({"sub_pc_type": "ilu"}, False),
    ({"pc_bjacobi_blocks": "4"}, False),                     # blocks other than a rank's
    ({"ic_compiled": "false"}, False),
])
def test_the_compiled_blocks_stand_in_only_for_what_they_compute(options, compiled):
    database = PETSc.Options(PREFIX)
    for key, value in options.items():
        database[key] = value
    try:
        assert block_ic.compiled("bjacobi") is compiled
        assert block_ic.compiled("asm") is False
    finally:
        for key in options:
            database.delValue(key)


def test_petsc_functions_missing_make_the_blocks_petscs_with_the_reason(monkeypatch):
    monkeypatch.setitem(block_ic.PETSC_SIGNATURES, "MatNoSuchFunction", [])
    library, reason = block_ic.petsc_functions()
    assert library is None
    assert "PETSc's functions not found through petsc4py" in reason
    assert "MatNoSuchFunction" in reason


def kgd_runs(pdflow, tmp_path, ranks):
    """kgd at 1 cm to 1 ms with the compiled blocks and with PETSc's: (history, solver) each."""
    runs = {}
    for name, options in (("compiled", []), ("petsc", ["-flow_ic_compiled", "false"])):
        out = tmp_path / name
        result = pdflow(["run", "kgd", "-o", out,
                         *sum((["--set", o] for o in KGD_1MS), []), "--", *options],
                        ranks=ranks)
        assert result.returncode == 0, result.stderr
        runs[name] = (read_history(out), read_summary(out)["flow_solver"])
    return runs


def same_run(runs):
    (ours, compiled), (theirs, petsc) = runs["compiled"], runs["petsc"]
    assert compiled["sub_pc"] == "icc(1), compiled, 0 shifted"
    assert petsc["sub_pc"] == "icc(1)"
    assert compiled["iterations_total"] == petsc["iterations_total"]
    assert np.array_equal(ours["crack_length"], theirs["crack_length"])
    for column in ("p_inlet", "volume_crack", "crack_mouth_opening"):
        scale = np.abs(theirs[column]).max()
        assert np.abs(ours[column] - theirs[column]).max() <= 1e-9 * scale, column


@pytest.mark.slow
def test_kgd_takes_petscs_iterations_and_answer_with_the_compiled_blocks(pdflow, tmp_path):
    same_run(kgd_runs(pdflow, tmp_path, None))


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("ranks", [2, 3])
def test_the_compiled_blocks_are_one_a_rank_as_petscs(pdflow, tmp_path, ranks):
    same_run(kgd_runs(pdflow, tmp_path, ranks))
