"""The FE file formats: the native NPZ (round trip, versions, declared
units checked against a body built directly in mm-t-s), Matrix Market,
Abaqus *MATRIX GENERATE text and Nastran DMIG punch text.  The test writes
every file itself in the tool's documented layout (writers below, not the
package's), and the same body read from each format gives the same
equations."""
import dataclasses
import functools

import casadi as ca
import numpy as np
import pytest
import scipy.io
import scipy.sparse as sps

from generator import DomainError, Frame, Model, ModelDefinitionError, ValueTypeError
from generator.components import fe_reduce
from generator.components.fe_body import add_fe_body
from generator.components.fe_build import fe_beam
from generator.components.fe_data import read_fe_native, write_fe_native
from generator.components.fe_readers import read_fe_abaqus, read_fe_dmig, read_fe_matrix_market

LABEL0 = 101


@functools.lru_cache(maxsize=None)
def body(units="SI"):
    """A 6-element cantilever with torsion (7 nodes x 6 DOFs), in SI or
    built directly from mm-t-s numbers (1 t mm / s^2 = 1 N)."""
    if units == "SI":
        return fe_beam(4.0, 6, rhoA=3.0, EI_2=900.0, EI_3=500.0, EA=1e7, GJ=700.0, rhoJ=0.02, first_label=LABEL0)
    return fe_beam(4000.0, 6, rhoA=3.0e-6, EI_2=900.0e6, EI_3=500.0e6, EA=1e7, GJ=700.0e6, rhoJ=0.02,
                   first_label=LABEL0)


def node_table(d):
    return [[int(lab)] + list(map(float, x)) for lab, x in zip(d.node_ids, d.nodes)]


def attach_pairs(d):
    return [(int(d.node_ids[d.dofs[r, 0]]), int(d.dofs[r, 1])) for r in d.attach]


def dof_pairs(d):
    return [(int(d.node_ids[n]), int(c)) for n, c in d.dofs]


def equations(d, tag):
    """Mass matrix and forcing of a hub-mounted FE body at a random state,
    and the instruction count of the forcing."""
    m = Model(f"fmt_{tag}")
    w = ca.vertcat(*[m.parameter(f"w{i}", 0.1 * (i + 1), "rad/s", "rate") for i in range(3)])
    add_fe_body(m, Frame(w, name="hub"), "f", data=d, modes=5, root=(0.5, 0.1, 0), stiffening=False)
    m.set_operating_point({}, kind="nominal")
    F = m.functions()
    x = np.linspace(-0.3, 0.4, m.x.numel())
    p = m.param_vector()
    Mx = np.array(F["mass_matrix"](0.0, x, p)[0])
    f = np.array(F["forcing"](0.0, x, [], p))
    return Mx, f, F["forcing"].n_instructions()


def test_native_round_trip_gives_the_same_equations(tmp_path):
    d = body()
    path = write_fe_native(d, str(tmp_path / "beam.npz"))
    r = read_fe_native(path)
    assert np.array_equal(r.nodes, d.nodes) and np.array_equal(r.dofs, d.dofs)
    assert (r.M != d.M).nnz == 0 and (r.K != d.K).nnz == 0
    assert np.array_equal(r.elements["beam"]["props"], d.elements["beam"]["props"])
    a, b = equations(d, "a"), equations(r, "b")
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2]


def test_native_units_declared_by_the_file(tmp_path):
    """The same beam built from mm, t, s numbers and written with those
    units reads back as the SI body: frequencies and the stiffening
    invariants (from the converted element data) to 1e-11."""
    path = write_fe_native(body("mm"), str(tmp_path / "mm.npz"), units=("mm", "t", "s"))
    r = read_fe_native(path)
    assert np.allclose(r.nodes, body().nodes, rtol=1e-12, atol=1e-12)
    a = fe_reduce.reduce(body(), 4)
    b = fe_reduce.reduce(r, 4)
    assert np.allclose(b.eigenvalues, a.eigenvalues, rtol=1e-11)
    assert np.allclose(b.invariants.KG, a.invariants.KG, rtol=1e-9, atol=1e-11 * np.abs(a.invariants.KG).max())
    assert np.allclose(b.invariants.gram, a.invariants.gram, rtol=1e-9, atol=1e-11 * np.abs(a.invariants.gram).max())


def test_native_bad_files(tmp_path):
    d = body()
    path = write_fe_native(d, str(tmp_path / "ok.npz"))
    z = dict(np.load(path))
    bad = dict(z, version=np.array(2))
    np.savez(str(tmp_path / "v2.npz"), **bad)
    with pytest.raises(ValueTypeError, match="version 2 is not supported"):
        read_fe_native(str(tmp_path / "v2.npz"))
    np.savez(str(tmp_path / "u.npz"), **dict(z, units=np.array(["furlong", "kg", "s"])))
    with pytest.raises(DomainError, match="unknown length unit 'furlong'"):
        read_fe_native(str(tmp_path / "u.npz"))
    z2 = dict(z)
    del z2["K_v"]
    np.savez(str(tmp_path / "k.npz"), **z2)
    with pytest.raises(ValueTypeError, match="K needs the arrays K_i, K_j, K_v"):
        read_fe_native(str(tmp_path / "k.npz"))
    Kv = z["K_v"].copy()
    Kv[3] *= 2
    np.savez(str(tmp_path / "s.npz"), **dict(z, K_v=Kv))
    with pytest.raises(DomainError, match="K is not symmetric"):
        read_fe_native(str(tmp_path / "s.npz"))
    with pytest.raises(DomainError, match="does not exist"):
        read_fe_native(str(tmp_path / "none.npz"))


# ---------------------------------------------------------------------------
def write_mm(d, tmp_path):
    scipy.io.mmwrite(str(tmp_path / "M.mtx"), sps.tril(d.M).tocoo(), symmetry="symmetric", precision=17)
    scipy.io.mmwrite(str(tmp_path / "K.mtx"), sps.tril(d.K).tocoo(), symmetry="symmetric", precision=17)
    with open(tmp_path / "nodes.csv", "w") as fh:
        fh.write("label,x,y,z\n" + "".join(f"{r[0]},{r[1]!r},{r[2]!r},{r[3]!r}\n" for r in node_table(d)))
    with open(tmp_path / "dofs.csv", "w") as fh:
        fh.write("node,component\n" + "".join(f"{a},{c}\n" for a, c in dof_pairs(d)))


def write_abaqus(d, tmp_path):
    """Abaqus *MATRIX OUTPUT, FORMAT=MATRIX INPUT: 'row node, row DOF,
    column node, column DOF, value', lower triangle."""
    labs = dof_pairs(d)
    for name, A in (("STIF1", d.K), ("MASS1", d.M)):
        A = sps.tril(A).tocoo()
        lines = ["** Abaqus matrix output", f"** {name}"]
        for i, j, v in sorted(zip(A.row, A.col, A.data)):
            (ni, ci), (nj, cj) = labs[i], labs[j]
            lines.append(f"{ni},{ci}, {nj},{cj}, {float(v)!r}")
        (tmp_path / f"job_{name}.mtx").write_text("\n".join(lines) + "\n")


def _f16(v):
    s = f"{v:16.9E}".replace("E", "D")
    assert len(s) == 16
    return s


def write_dmig_punch(d, path, names=("MAAX", "KAAX")):
    """DMIG punch text as Nastran writes it: large field (DMIG*, 16
    characters, '*' continuations), symmetric IFO = 6, upper triangle by
    column, one (G, C, A) per continuation, 10 significant digits; GRID
    cards in large field."""
    labs = dof_pairs(d)
    out = []
    for name, A in zip(names, (d.M, d.K)):
        out.append(f"{'DMIG':<8}{name:<8}{0:>8}{6:>8}{2:>8}{2:>8}")
        A = sps.triu(A).tocsc()
        for j in range(A.shape[1]):
            rows = A.indices[A.indptr[j]:A.indptr[j + 1]]
            vals = A.data[A.indptr[j]:A.indptr[j + 1]]
            if not rows.size:
                continue
            gj, cj = labs[j]
            out.append(f"{'DMIG*':<8}{name:<16}{gj:>16}{cj:>16}{'':16}")
            for i, v in sorted(zip(rows, vals)):
                gi, ci = labs[i]
                out.append(f"{'*':<8}{gi:>16}{ci:>16}{_f16(v)}{'':16}")
    for lab, x, y, z in node_table(d):
        out.append(f"{'GRID*':<8}{lab:>16}{0:>16}{_f16(x)}{_f16(y)}")
        out.append(f"{'*':<8}{_f16(z)}")
    path.write_text("\n".join(out) + "\n")


def write_dmig_free(d, path):
    """The same matrices in free-field format with full precision."""
    labs = dof_pairs(d)
    out = []
    for name, A in (("MAAX", d.M), ("KAAX", d.K)):
        out.append(f"DMIG,{name},0,6,2,2")
        A = sps.triu(A).tocsc()
        for j in range(A.shape[1]):
            rows = A.indices[A.indptr[j]:A.indptr[j + 1]]
            vals = A.data[A.indptr[j]:A.indptr[j + 1]]
            gj, cj = labs[j]
            entries = [f"{labs[i][0]},{labs[i][1]},{float(v)!r}" for i, v in sorted(zip(rows, vals))]
            out.append(f"DMIG,{name},{gj},{cj},," + ",,".join(entries))
    path.write_text("\n".join(out) + "\n")


def test_four_formats_give_the_same_equations(tmp_path):
    """Native, Matrix Market, Abaqus and DMIG (free field, full precision)
    files of one body give bit-identical mass matrices and forcing, and the
    same instruction count; the 10-digit DMIG punch agrees to 1e-8."""
    d = body()
    write_fe_native(d, str(tmp_path / "b.npz"))
    write_mm(d, tmp_path)
    write_abaqus(d, tmp_path)
    write_dmig_free(d, tmp_path / "free.pch")
    write_dmig_punch(d, tmp_path / "punch.pch")
    att = attach_pairs(d)
    nodes = str(tmp_path / "nodes.csv")
    reads = {
        "native": read_fe_native(str(tmp_path / "b.npz")),
        "mm": read_fe_matrix_market(str(tmp_path / "M.mtx"), str(tmp_path / "K.mtx"), nodes=nodes,
                                 dofs=str(tmp_path / "dofs.csv"), attach=att, units="SI"),
        "abaqus": read_fe_abaqus(str(tmp_path / "job_MASS1.mtx"), str(tmp_path / "job_STIF1.mtx"), nodes=nodes,
                              attach=att, units=["m", "kg", "s"]),
        "dmig": read_fe_dmig(str(tmp_path / "free.pch"), mass="MAAX", stiffness="KAAX", attach=att, units="SI",
                          nodes=node_table(d)),
    }
    ref = equations(reads["native"], "native")
    for k, r in reads.items():
        assert np.array_equal(r.dofs, d.dofs), k
        assert (r.M != d.M).nnz == 0 and (r.K != d.K).nnz == 0, k
        e = equations(r, k)
        assert np.array_equal(e[0], ref[0]) and np.array_equal(e[1], ref[1]) and e[2] == ref[2], k
    punch = read_fe_dmig(str(tmp_path / "punch.pch"), mass="MAAX", stiffness="KAAX", attach=att, units="SI")
    assert np.allclose(punch.nodes, d.nodes, rtol=1e-9, atol=1e-12)
    e = equations(punch, "punch")
    assert np.allclose(e[0], ref[0], rtol=1e-8, atol=1e-8 * np.abs(ref[0]).max())
    assert np.allclose(e[1], ref[1], rtol=1e-7, atol=1e-8 * np.abs(ref[1]).max())
    assert e[2] == ref[2]


def test_caller_units_convert_other_formats(tmp_path):
    """Abaqus files in mm, t, s (the body built from those numbers) read
    with units=['mm', 't', 's'] give the SI body's frequencies."""
    d = body("mm")
    write_abaqus(d, tmp_path)
    r = read_fe_abaqus(str(tmp_path / "job_MASS1.mtx"), str(tmp_path / "job_STIF1.mtx"), nodes=node_table(d),
                    attach=attach_pairs(d), units=["mm", "t", "s"])
    a = fe_reduce.modes(body(), 4)[0]
    assert np.allclose(fe_reduce.modes(r, 4)[0], a, rtol=1e-11)


def test_reader_errors_name_the_file_and_entry(tmp_path):
    d = body()
    write_abaqus(d, tmp_path)
    att = attach_pairs(d)
    M, K = str(tmp_path / "job_MASS1.mtx"), str(tmp_path / "job_STIF1.mtx")
    with pytest.raises(DomainError, match="node 105, which is not in the node table"):
        read_fe_abaqus(M, K, nodes=[r for r in node_table(d) if r[0] != 105], attach=att, units="SI")
    with pytest.raises(DomainError, match=r"attachment DOF \(node 999, component 1\)"):
        read_fe_abaqus(M, K, nodes=node_table(d), attach=[(999, 1)], units="SI")
    (tmp_path / "coord.mtx").write_text("1, 1, 2.0\n")
    with pytest.raises(ValueTypeError, match="FORMAT=COORDINATE"):
        read_fe_abaqus(str(tmp_path / "coord.mtx"), K, nodes=node_table(d), attach=att, units="SI")
    with pytest.raises(DomainError, match="unknown mass unit 'stone'"):
        read_fe_abaqus(M, K, nodes=node_table(d), attach=att, units=["m", "stone", "s"])
    write_dmig_punch(d, tmp_path / "p.pch")
    with pytest.raises(DomainError, match="no matrix 'KGG' .*KAAX, MAAX"):
        read_fe_dmig(str(tmp_path / "p.pch"), mass="MAAX", stiffness="KGG", attach=att, units="SI")
    lines = (tmp_path / "p.pch").read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("*") and k > 3)
    lines.insert(i, lines[i])          # an entry given twice
    (tmp_path / "dup.pch").write_text("\n".join(lines) + "\n")
    with pytest.raises(DomainError, match="given twice"):
        read_fe_dmig(str(tmp_path / "dup.pch"), mass="MAAX", stiffness="KAAX", attach=att, units="SI")
    with pytest.raises(DomainError, match="dofs_per_node"):
        write_mm(d, tmp_path)
        read_fe_matrix_market(str(tmp_path / "M.mtx"), str(tmp_path / "K.mtx"), nodes=node_table(d), attach=att,
                           units="SI")


def test_dofs_per_node_and_stiffening_needs_elements(tmp_path):
    """Matrix Market with dofs_per_node = 6 (node-table order) equals the
    explicit DOF table; without element data, stiffening is refused with a
    message that says what to do."""
    d = body()
    write_mm(d, tmp_path)
    r = read_fe_matrix_market(str(tmp_path / "M.mtx"), str(tmp_path / "K.mtx"), nodes=node_table(d),
                           dofs_per_node=6, attach=attach_pairs(d), units="SI")
    assert (r.M != d.M).nnz == 0
    with pytest.raises(ModelDefinitionError, match="'f'.*stiffening needs element data"):
        add_fe_body(Model("s"), Frame.fixed(), "f", data=r, modes=2)


def test_geometric_stiffness_given_as_matrices(tmp_path):
    """Stiffening from the twelve unit-load geometric stiffness matrices (KG,
    as an FE code would export them) instead of element data gives the same
    modal invariants, also through the native file."""
    d = body()
    kg = fe_reduce.unit_load_geometric(d)
    bare = dataclasses.replace(d, elements={}, KG=kg)
    a = fe_reduce.reduce(d, 4).invariants
    b = fe_reduce.reduce(bare, 4).invariants
    assert np.array_equal(a.KG, b.KG)
    r = read_fe_native(write_fe_native(bare, str(tmp_path / "kg.npz")))
    assert np.array_equal(fe_reduce.reduce(r, 4).invariants.KG, a.KG)
