"""walker9's mass matrix and forces written out as straight-line code, for the compiled step.

This module is the definition of what ``walker9_dynamics.mass_and_forces`` (generated from it,
checked in) computes for one state ``x = [q, qd]``: Kane's equations of the planar chain of
``Walker9Batch`` (its segment vectors, paths, chains and masses), ``M qdd = rhs`` with

* ``M = m_rot + sum_b m_b J_b^T J_b`` over the seven bodies' centres of mass;
* ``rhs = sum_b J_b^T m_b (-a_bias_b - g e_y) + B u + tau_passive + sum_c J_c^T F_c``: gravity
  and the velocity products, the six joint torques, the passive moments of
  ``passive_joint_moments`` and the contact law of ``contact.contact_force`` at the ten points
  (the fore-aft hip force added to the first, the trunk's centre of mass);
* with ``partials``, the stiff part of the forces' Jacobian that the Rosenbrock-W step uses
  (``walker9_kernel``): ``tau_q = sum_c J_c^T F_p J_c``, ``tau_v = sum_c J_c^T F_v J_c`` with
  ``contact.contact_partials``' ``F_p``, ``F_v``, and the passive moments' diagonal stiffness
  and damping.

Why generated: the chain's structure (which coordinates move which point, which vectors sum to
it) is fixed, and a loop over it reads index tables and branches at every term. Written out
with the indices as constants, the same operations in the same order run 1.6-2.2x faster: 0.44
against 0.97 us without the partials, 0.95 against 1.50 us with them (the loops it replaced in
``walker9_kernel`` at ef851fd, timed in one process, 2026-12-24, docs/results/2026-12-24.md).
One function with a ``partials`` flag, which numba compiles once for each constant value the
callers pass, so that the two forms are one text.
Numba caches compiled code per source file, so the generated code is a file of the package,
not an ``exec``: ``python -m exo_plant.models.walker9_codegen PATH`` writes it, and
``exo_plant/test/test_walker9_codegen.py`` fails when it is not current.

Exactness rules the emitted text, so that it gives the loops' bits: sums are accumulated in the
loops' order, products keep their grouping (``a * b * c`` is ``(a * b) * c``, a factor that is
not a name is parenthesized), and the constant Jacobian entries of the base columns (``1``,
``0``) are folded: a product with ``1.0`` is its other factor (exact), and a term with a factor
``0.0`` is left out. That is exact for finite numbers but for the sign of a zero sum, which
nothing here can turn into a nonzero difference (no division by it, no ``atan2``); a state
that is not finite ends the run anyway. Measured when it was written: the loops' ``M``,
``rhs``, ``tau_q`` and ``tau_v`` equal bit for bit over 500 random states, the walks' states
bit for bit, and every golden score of ``tests/test_golden_scores.py`` to its 1e-12.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from exo_plant.models.walker9 import NQ, Walker9Params
from exo_plant.models.walker9_batch import Walker9Batch

N_BODIES = 7
N_POINTS = 17  # 7 centres of mass, then the 10 contact points
N_CONTACT = 10


def _sparse_rows(dense: np.ndarray, first: tuple[int, ...] = ()) -> list[list[int]]:
    """Each row's nonzero columns, after ``first``."""
    return [[*first, *np.flatnonzero(row).tolist()] for row in dense]


class Structure:
    """The chain's structure, which no parameter changes (``Walker9Batch`` builds it).

    ``vec_seg``: the segment of each of the 15 segment vectors; ``chain[i]``: the segments
    coordinate ``q[2 + i]`` turns; ``paths``: the vectors summed to each of the 17 points, then
    to the joint origins of coordinates 2 to 8; ``columns``: the coordinates each point's
    Jacobian has (``0, 1`` and its chain).
    """

    def __init__(self, b: Walker9Batch) -> None:
        self.vec_seg = [int(s) for s in b._vec_seg]
        self.chain = [np.flatnonzero(row).tolist() for row in b._chain]
        self.paths = _sparse_rows(b._paths)
        self.columns = _sparse_rows(b._mask, (0, 1))


def _jacobian_entry(p: int, row: int, j: int) -> str:
    """The name (or literal) of ``J_p[row, j]``: the base columns are constants."""
    if j < 2:
        return "1.0" if row == j else "0.0"
    return f"j{'xy'[row]}{p}_{j}"


def _group(e: str) -> str:
    """``e`` as one operand: a name or literal as it is, anything else in parentheses."""
    return e if e.replace("_", "").replace(".", "").isalnum() else f"({e})"


def _mul(a: str, b: str) -> str:
    """``a * b``, with the literal ``0.0`` and ``1.0`` of the base columns folded."""
    if "0.0" in (a, b):
        return "0.0"
    if a == "1.0":
        return b
    if b == "1.0":
        return a
    return f"{_group(a)} * {_group(b)}"


def _add(*terms: str) -> str:
    """The sum of ``terms``, left to right, the ``0.0`` ones left out.

    A term after the first that is itself a sum is parenthesized, so that it is added as one.
    """
    kept = [t for t in terms if t != "0.0"]
    if not kept:
        return "0.0"
    return " + ".join([kept[0], *(f"({t})" if " + " in t else t for t in kept[1:])])


def _accumulate(emit: Callable[[str], None], indent: str, target: str, e: str) -> None:
    """``target += e``, unless ``e`` is the literal zero."""
    if e != "0.0":
        emit(f"{indent}{target} += {e}")


def _passive(emit: Callable[[str], None], partials: bool) -> None:
    """The passive moments (``passive_joint_moments``) or, ``partials``, their derivatives."""
    emit("    if partials and cs[8] != 0.0:" if partials else "    if cs[8] != 0.0:")
    emit("        k1, k2, bp = cs[5], cs[6], cs[7]")
    for i in range(6):
        emit(f"        th = x[{3 + i}]")
        emit(f"        over = max(th - t.upper[{i}], 0.0)")
        emit(f"        under = min(th - t.lower[{i}], 0.0)")
        if partials:
            emit(f"        Q{3 + i}_{3 + i} += -k1 - 2.0 * k2 * (over - under)")
            emit(f"        V{3 + i}_{3 + i} -= bp")
        else:
            damping = f"bp * x[{NQ + 3 + i}]"
            emit(f"        f{3 + i} += -k1 * th - {damping} - k2 * (over * over - under * under)")


def _kinematics(emit: Callable[[str], None], s: Structure) -> None:
    """The kinematics as locals.

    Segment angles and rates, the turned vectors, the points (``pNx``, ``pNy``), the bodies'
    bias accelerations (``pNbx``, ``pNby``), the joint origins (``oJx``, ``oJy``) and the
    Jacobian columns (``jxN_J``, ``jyN_J``).
    """
    for seg in range(7):
        emit(f"    a{seg} = 0.0")
        emit(f"    r{seg} = 0.0")
    for i, segs in enumerate(s.chain):
        for seg in segs:
            emit(f"    a{seg} += x[{2 + i}]")
            emit(f"    r{seg} += x[{NQ + 2 + i}]")
    for seg in range(7):
        emit(f"    c{seg} = math.cos(a{seg})")
        emit(f"    s{seg} = math.sin(a{seg})")
    for v, seg in enumerate(s.vec_seg):
        emit(f"    lx, ly = vl[0, {v}], vl[1, {v}]")
        emit(f"    vx{v} = lx * c{seg} - ly * s{seg}")
        emit(f"    vy{v} = lx * s{seg} + ly * c{seg}")
    for p, path in enumerate(s.paths):
        tag = f"p{p}" if p < N_POINTS else f"o{p - N_POINTS + 2}"
        bias = p < N_BODIES  # the bodies' bias accelerations are the only ones used
        emit(f"    {tag}x, {tag}y = x[0], x[1]")
        if bias:
            emit(f"    {tag}bx, {tag}by = 0.0, 0.0")
        for v in path:
            seg = s.vec_seg[v]
            emit(f"    {tag}x += vx{v}")
            emit(f"    {tag}y += vy{v}")
            if bias:
                emit(f"    {tag}bx -= r{seg} * r{seg} * vx{v}")
                emit(f"    {tag}by -= r{seg} * r{seg} * vy{v}")
    for p in range(N_POINTS):
        for j in s.columns[p][2:]:
            emit(f"    jx{p}_{j} = o{j}y - p{p}y")
            emit(f"    jy{p}_{j} = p{p}x - o{j}x")


def _contact(emit: Callable[[str], None], s: Structure) -> None:
    """The contact law at the ten points into ``f`` and, if ``partials``, ``Q``, ``V``."""
    emit("    k, bc, mu, v0 = cs[1], cs[2], cs[3], cs[4]")
    emit("    use_contact = cs[9] != 0.0")
    for c in range(N_CONTACT):
        p = N_BODIES + c
        cols = s.columns[p]
        J = partial(_jacobian_entry, p)
        emit(f"    # {p}: contact point {c}")
        emit("    fx, fy = 0.0, 0.0")
        emit("    if use_contact:")
        emit("        xd, yd = 0.0, 0.0")
        for j in cols:
            _accumulate(emit, "        ", "xd", _mul(J(0, j), f"x[{NQ + j}]"))
            _accumulate(emit, "        ", "yd", _mul(J(1, j), f"x[{NQ + j}]"))
        emit(f"        y = p{p}y")
        emit("        d = 0.5 * (abs(y) - y)")
        emit("        spring = k * d * d * d - y")
        emit("        damping = 1.0 - bc * yd")
        emit("        fy = spring * damping")
        emit("        sg = math.tanh(xd / (2.0 * v0))")
        emit("        fx = -mu * fy * sg")
        emit("        if partials:")
        emit("            dfy_dy = -(3.0 * k * d * d + 1.0) * damping")
        emit("            dfy_dyd = -bc * spring")
        emit("            dfx_dy = -mu * sg * dfy_dy")
        emit("            dfx_dxd = -mu * fy * (1.0 - sg * sg) / (2.0 * v0)")
        emit("            dfx_dyd = -mu * sg * dfy_dyd")
        for i in cols:
            rq = _add(_mul(J(0, i), "dfx_dy"), _mul(J(1, i), "dfy_dy"))
            rv = _mul(J(1, i), "dfy_dyd")
            if _group(rq) != rq:  # a sum or product: computed once for the row
                emit(f"            rq = {rq}")
                rq = "rq"
            if _group(rv) != rv:
                emit(f"            rv = {rv}")
                rv = "rv"
            for j in cols:
                ax, ay = J(0, j), J(1, j)
                _accumulate(emit, "            ", f"Q{i}_{j}", _mul(rq, ay))
                row = _add(_mul("dfx_dxd", ax), _mul("dfx_dyd", ay))
                v = _add(_mul(J(0, i), row), _mul(rv, ay))
                _accumulate(emit, "            ", f"V{i}_{j}", v)
        if c == 0:
            emit("    fx += hip")
        for j in cols:
            _accumulate(emit, "    ", f"f{j}", _add(_mul(J(0, j), "fx"), _mul(J(1, j), "fy")))


def _function(s: Structure) -> list[str]:
    """The generated function's lines."""
    lines: list[str] = []
    emit = lines.append
    emit("")
    emit("")
    emit('@njit(cache=True, error_model="numpy")')
    emit("def mass_and_forces(")
    emit("    t: KernelTables,")
    emit("    x: np.ndarray,")
    emit("    u: np.ndarray,")
    emit("    hip: float,")
    emit("    mass: np.ndarray,")
    emit("    rhs: np.ndarray,")
    emit("    tau_q: np.ndarray,")
    emit("    tau_v: np.ndarray,")
    emit("    partials: bool,")
    emit(") -> None:")
    emit('    """``M``, ``rhs`` at ``x = [q, qd]``, hip force ``hip``; ``tau_q``, ``tau_v`` too.')
    emit("")
    emit("    ``M``, ``tau_q``, ``tau_v`` are (9, 9), ``rhs`` (9); the partials are written only")
    emit("    with ``partials``. See the module. Callers pass ``partials`` as a constant: numba")
    emit("    then compiles one version for each, without the other's branches.")
    emit('    """')
    emit("    vl, tm, mr, cs = t.vec_local, t.mass, t.m_rot, t.consts")
    _kinematics(emit, s)
    for i in range(NQ):
        for j in range(i, NQ):
            emit(f"    M{i}_{j} = mr[{i}, {j}]")
        emit(f"    f{i} = 0.0")
    emit("    g = cs[0]")
    for b in range(N_BODIES):
        cols = s.columns[b]
        J = partial(_jacobian_entry, b)
        emit(f"    m = tm[{b}]")
        emit(f"    wx, wy = -p{b}bx * m, (-g - p{b}by) * m")
        for ci, i in enumerate(cols):
            _accumulate(emit, "    ", f"f{i}", _add(_mul(J(0, i), "wx"), _mul(J(1, i), "wy")))
            for j in cols[ci:]:
                inner = _add(_mul(J(0, i), J(0, j)), _mul(J(1, i), J(1, j)))
                _accumulate(emit, "    ", f"M{i}_{j}", _mul("m", inner))
    for i in range(6):
        emit(f"    f{3 + i} += u[{i}]")
    _passive(emit, False)
    for i in range(NQ):
        for j in range(NQ):
            emit(f"    Q{i}_{j} = 0.0")
            emit(f"    V{i}_{j} = 0.0")
    _contact(emit, s)
    for i in range(NQ):
        for j in range(NQ):
            emit(f"    mass[{i}, {j}] = M{min(i, j)}_{max(i, j)}")
        emit(f"    rhs[{i}] = f{i}")
    _passive(emit, True)
    emit("    if partials:")
    for i in range(NQ):
        for j in range(NQ):
            emit(f"        tau_q[{i}, {j}] = Q{i}_{j}")
            emit(f"        tau_v[{i}, {j}] = V{i}_{j}")
    return lines


HEADER = '''"""walker9's mass matrix and forces, straight-line: GENERATED by walker9_codegen.

Do not edit: ``python -m exo_plant.models.walker9_codegen PATH`` rewrites it (PATH: this file,
``ros_ws/src/exo_plant/exo_plant/models/walker9_dynamics.py``), and
``exo_plant/test/test_walker9_codegen.py`` fails when it is not current. What it computes, and
why it is generated, is in ``walker9_codegen``'s docstring.
"""

# ruff: noqa: F841
# fmt: off

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    from exo_plant.models.walker9_kernel import KernelTables
'''


def source() -> str:
    """The text of ``walker9_dynamics.py`` for the chain of the default walker."""
    s = Structure(Walker9Batch(Walker9Params.from_yaml()))
    lines = _function(s)
    return HEADER + "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Write the generated module to PATH."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("path", type=Path, help="where to write walker9_dynamics.py")
    args = parser.parse_args(argv)
    try:
        args.path.write_text(source())
    except OSError as err:
        print(f"walker9_codegen: cannot write {args.path}: {err.strerror or err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
