"""Finite elements of :mod:`sloshsim.axisym`: the meridian mesh and the m = 1 solves.

The liquid's meridian section {0 ≤ z ≤ h, 0 ≤ r ≤ R(z)} is the image of the unit
square (s, τ) under

    z = (1 − s) q(τ) + s Z(τ),    r = s R(z),

where Z(τ) runs up the wall by arc length (τ = 0 at the bottom's outer corner or
the pole, τ = 1 at the contact line) and q(τ) up the axis.  For every fixed s
the height z grows with τ and r/R(z) = s, so the map is one-to-one for any
profile that is a function of height: rows (τ fixed) run from the axis to the
wall, columns (s fixed) from the bottom to the free surface, which is the row
τ = 1 (r = s a).  With a flat bottom q = Z (horizontal rows; the cylinder's
mesh is a rectangle's); with a pole (R(0) = 0) q = h τ, so the rows tilt and
the bottom row collapses into a fan around the pole.  Columns are graded toward
the wall and rows toward the surface, with a power law x = 1 − (1 − ξ)^β whose
β follows the contact-line angle (docs/axisymmetric.md).

The elements are quadratic triangles (P2), isoparametric: the mid-side node of
every wall edge lies on the wall, so the curved wall is represented to O(h³).
The m = 1 fields vanish on the axis (Dirichlet there); the weak forms carry the
azimuthal factor cos θ integrated out (every integral over θ gives π).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np
import numpy.typing as npt
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from ._typing import FloatArray

if TYPE_CHECKING:
    import skfem

#: The wall, radius (m) at heights z (m), vectorized.
RadiusFn: TypeAlias = Callable[[FloatArray], FloatArray]
#: Integer index arrays (mesh connectivity, DOF numbers).
IntArray: TypeAlias = npt.NDArray[np.integer[Any]]

__all__ = ["Solution", "solve", "wall_grid", "grading_exponent"]


@dataclass(frozen=True)
class Solution:
    """The m = 1 fields of one tank at one fill level, reduced to what the parameters need.

    Arrays are over the discrete sloshing modes, lowest first (shape ``(K,)``).
    """

    kappa: FloatArray  # κ_n = ω_n²/g, 1/m
    norm: FloatArray  # N_n = ∫_FS F_n² r dr (F_n scaled to N_n = 1 m², sign: F_n(a) >= 0)
    moment: FloatArray  # b_n = ∫_FS F_n r² dr / N_n
    pitch: FloatArray  # c_n = ∫_FS Ψ F_n r dr / N_n
    wall: FloatArray  # F_n(a), at the contact line
    lid: float  # ∫∫ (Ψ_r² + Ψ_z² + Ψ²/r²) r dr dz = I_lid / (ρπ), m⁵
    elements: int
    dofs: int
    surface_r: FloatArray  # surface nodes (axis excluded), m, ascending
    surface_modes: FloatArray  # (K, len(surface_r)): F_n at those nodes


def grading_exponent(contact_angle: float) -> float:
    """β of the power-law grading toward the contact line for an interior angle (rad).

    A mode behaves like ρ^(π/θ) at a corner of interior angle θ between the
    wall and the free surface; quadratic elements keep their rate O(N⁻⁴) for
    eigenvalues on a mesh graded as (ξ)^β toward it when β > 2θ/π (Babuška's
    condition).  For θ ≤ 90° the modes are smooth there and a mild β = 1.5
    clusters nodes toward the surface, where deep tanks' modes live.
    """
    return max(1.5, 1.15 * 2.0 * contact_angle / np.pi)


def _graded(n: int, beta: float) -> FloatArray:
    xi = np.linspace(0.0, 1.0, n + 1)
    out = 1.0 - (1.0 - xi) ** beta
    out[-1] = 1.0
    return out


def wall_grid(
    radius_fn: RadiusFn, h: float, a: float, n: int, beta: float, breaks: Iterable[float] = ()
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Wall nodes: their arc-length parameter τ_j (0 at the bottom, 1 at the contact line),
    heights z_j and the heights of the edge midpoints, m.

    Measured down the wall from the contact line, the first rows (``n`` of them)
    cover an arc of length min(a, L) (a the free-surface radius, the scale of the modes there,
    L the wetted wall's length; a wall shorter than a/2 gets proportionally fewer
    rows, at least 12) with the power-law grading (j/n)^β; below, the rows grow by
    at most 15 % a row up to the size 2 max(L, a)/n and stay so to the bottom.
    Every profile corner in ``breaks`` (heights in (0, h)) becomes a node.
    """
    # Corners at the bottom or at the surface (to round-off) are no rows of their own.
    breaks = [b for b in breaks if 1e-9 * h < b < h * (1.0 - 1e-9)]
    # A dense polyline for the arc length: z clustered as u² toward the bottom,
    # where a pole's R ~ √z has an infinite slope.
    u = np.linspace(0.0, 1.0, 2001)
    zs = np.union1d(h * u * u, [b for b in breaks if 0.0 < b < h])
    rs = radius_fn(zs)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(zs), np.diff(rs)))])
    length = arc[-1]
    top = min(a, length)
    # A wall shorter than a/2 (a shallow layer) gets proportionally fewer rows.
    k = max(12, min(n, int(np.ceil(2.0 * n * top / a))))
    rows = list(top * (np.arange(k + 1) / k) ** beta)
    step, largest = rows[-1] - rows[-2], 2.0 * max(length, a) / n
    while rows[-1] < length * (1.0 - 1e-12):
        step = min(step * 1.15, largest)
        rows.append(rows[-1] + step)
    d = np.array(rows)
    if len(d) > k + 1 and length - d[-2] < 0.5 * (d[-2] - d[-3] if len(d) > 2 else step):
        d = np.delete(d, -2)  # no sliver row at the bottom
    d[-1] = length
    tau = 1.0 - d[::-1] / length
    # A corner moves the nearest free node onto it if that is close, else becomes a node itself.
    snapped = np.zeros(tau.size, dtype=bool)
    snapped[[0, -1]] = True
    extra: list[float] = []
    for b in sorted(breaks):
        if not 0.0 < b < h:
            continue
        tb = float(np.interp(b, zs, arc)) / length
        j = int(np.argmin(np.abs(tau - tb)))
        gap = tau[min(j + 1, tau.size - 1)] - tau[max(j - 1, 0)]
        if not snapped[j] and abs(tau[j] - tb) < 0.25 * gap:
            tau[j], snapped[j] = tb, True
        else:
            extra.append(tb)
    tau = np.unique(np.concatenate([tau, extra]))
    frac = arc / length
    z_nodes = np.interp(tau, frac, zs)
    z_mid = np.interp(0.5 * (tau[1:] + tau[:-1]), frac, zs)
    z_nodes[0], z_nodes[-1] = 0.0, h
    return tau, z_nodes, z_mid


def _mesh(radius_fn: RadiusFn, h: float, n: int, beta: float, breaks: Iterable[float]) -> skfem.MeshTri2:
    from skfem import MeshTri1, MeshTri2

    a = float(radius_fn(np.array([h]))[0])
    tau, zw, zw_mid = wall_grid(radius_fn, h, a, n, beta, breaks)
    rows, columns = len(tau) - 1, n
    s = _graded(columns, beta)
    pole = radius_fn(np.array([0.0]))[0] == 0.0
    q = h * tau if pole else zw
    Z = (1.0 - s[:, None]) * q[None, :] + s[:, None] * zw[None, :]  # (columns+1, rows+1)
    Z[:, -1] = h
    Z[-1, :] = zw
    R = s[:, None] * radius_fn(Z.ravel()).reshape(Z.shape)
    R[0, :] = 0.0
    j0 = 1 if pole else 0
    pts = [np.stack([R[:, j0:].ravel(order="F"), Z[:, j0:].ravel(order="F")])]
    index = np.full(Z.shape, -1)
    index[:, j0:] = np.arange((columns + 1) * (rows + 1 - j0)).reshape((rows + 1 - j0, columns + 1)).T
    tris = []
    if pole:
        pole_id = (columns + 1) * (rows + 1 - j0)
        pts.append(np.array([[0.0], [0.0]]))
        index[:, 0] = pole_id
        i = np.arange(columns)
        tris.append(np.stack([np.full(columns, pole_id), index[i + 1, 1], index[i, 1]]))
    p = np.hstack(pts)
    ii_grid, jj_grid = np.meshgrid(np.arange(columns), np.arange(j0, rows), indexing="ij")
    ii, jj = ii_grid.ravel(), jj_grid.ravel()
    # Quad corners counter-clockwise in (s, τ), which the map keeps counter-clockwise in (r, z).
    c0, c1, c2, c3 = index[ii, jj], index[ii + 1, jj], index[ii + 1, jj + 1], index[ii, jj + 1]
    # Split each quad along its shorter diagonal.
    short = np.sum((p[:, c0] - p[:, c2]) ** 2, axis=0) <= np.sum((p[:, c1] - p[:, c3]) ** 2, axis=0)
    t1 = np.where(short, np.stack([c0, c1, c2]), np.stack([c0, c1, c3]))
    t2 = np.where(short, np.stack([c0, c2, c3]), np.stack([c1, c2, c3]))
    tris += [t1, t2]
    t = np.hstack(tris)
    m1 = MeshTri1(p, t, sort_t=False, validate=False)
    f = m1.facets
    mid = 0.5 * (p[:, f[0]] + p[:, f[1]])
    # Curve the wall: the mid-side node of each wall edge onto the wall.
    wall_row = np.full(p.shape[1], -1)
    wall_row[index[-1, j0:]] = np.arange(j0, rows + 1)
    if pole:
        wall_row[index[-1, 0]] = 0
    w0, w1 = wall_row[f[0]], wall_row[f[1]]
    on_wall = (w0 >= 0) & (w1 >= 0) & (np.abs(w0 - w1) == 1)
    zm = zw_mid[np.minimum(w0, w1)[on_wall]]
    mid[:, on_wall] = np.stack([radius_fn(zm), zm])
    mesh = MeshTri2(np.hstack([p, mid]), t, sort_t=False, validate=False)
    return mesh


_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(6)
_GAUSS_X, _GAUSS_W = 0.5 * (_GAUSS_X + 1.0), 0.5 * _GAUSS_W
# Quadratic Lagrange shape functions on an edge, nodes ξ = 0, 1 (vertices) and ½ (mid-side).
_EDGE_N = np.stack([(1 - _GAUSS_X) * (1 - 2 * _GAUSS_X), _GAUSS_X * (2 * _GAUSS_X - 1), 4 * _GAUSS_X * (1 - _GAUSS_X)])
_EDGE_DN = np.stack([4 * _GAUSS_X - 3, 4 * _GAUSS_X - 1, 4 - 8 * _GAUSS_X])


class _EdgeQuadrature:
    """Gauss quadrature on curved P2 boundary edges (the traces of the P2 basis are the edge's
    quadratic Lagrange functions, so no inverse element map is needed)."""

    def __init__(self, mesh: skfem.MeshTri2, facets: IntArray, nv: int) -> None:
        f = mesh.facets[:, facets]
        self.dofs = np.stack([f[0], f[1], nv + facets])  # (3, nf)
        nodes = mesh.doflocs[:, self.dofs]  # (2, 3, nf)
        self.x = np.einsum("dkf,kq->dfq", nodes, _EDGE_N)  # (2, nf, nq)
        tangent = np.einsum("dkf,kq->dfq", nodes, _EDGE_DN)
        length = np.hypot(tangent[0], tangent[1])
        n = np.stack([tangent[1], -tangent[0]]) / length
        # Outward: away from the element's centroid.
        elem = mesh.f2t[0, facets]
        inward = mesh.doflocs[:, mesh.t[:, elem]].mean(axis=1) - nodes[:, 2]  # (2, nf)
        flip = np.sign(np.einsum("df,df->f", n[:, :, 0], inward))
        self.n = -n * flip[None, :, None]
        self.w = length * _GAUSS_W  # (nf, nq)

    def vector(self, g: FloatArray, ndofs: int) -> FloatArray:
        """∫ g φ_i dl for every global DOF i (``g`` of shape (nf, nq))."""
        out = np.zeros(ndofs)
        np.add.at(out, self.dofs, np.einsum("fq,kq->kf", g * self.w, _EDGE_N))
        return out

    def matrix(self, g: FloatArray, ndofs: int) -> scipy.sparse.csr_matrix:
        """∫ g φ_i φ_j dl as a sparse (ndofs, ndofs) matrix."""
        vals = np.einsum("fq,kq,lq->klf", g * self.w, _EDGE_N, _EDGE_N)
        rows = np.broadcast_to(self.dofs[:, None, :], vals.shape)
        cols = np.broadcast_to(self.dofs[None, :, :], vals.shape)
        return scipy.sparse.coo_matrix((vals.ravel(), (rows.ravel(), cols.ravel())), shape=(ndofs, ndofs)).tocsr()


def solve(radius_fn: RadiusFn, h: float, z_cg: float, *, n: int, beta: float, breaks: Iterable[float] = ()) -> Solution:
    """Sloshing modes and the pitch potential of the liquid below z = h (z from the bottom), on P2 elements."""
    from skfem import Basis, BilinearForm, ElementTriP2, asm

    mesh = _mesh(radius_fn, h, n, beta, breaks)
    e = ElementTriP2()
    basis = Basis(mesh, e, intorder=4)
    x = basis.doflocs
    on_axis = x[0] == 0.0
    on_top = np.abs(x[1] - h) <= 1e-12 * h
    m1f = mesh.facets
    bfac = mesh.boundary_facets()
    fz = mesh.p[1, m1f[:, bfac]]
    fr = mesh.p[0, m1f[:, bfac]]
    top_f = bfac[np.all(np.abs(fz - h) <= 1e-12 * h, axis=0)]
    axis_f = bfac[np.all(fr == 0.0, axis=0)]
    wall_f = np.setdiff1d(bfac, np.union1d(top_f, axis_f))

    def weak_form(u: Any, v: Any, w: Any) -> Any:  # skfem's DiscreteFields and FormExtraParams
        r = w.x[0]
        return (u.grad[0] * v.grad[0] + u.grad[1] * v.grad[1]) * r + u * v / r

    # BilinearForm is untyped (skfem has no annotations): applied as a call, not as a decorator.
    stiffness = BilinearForm(weak_form)

    nv = int(mesh.t.max()) + 1
    K = asm(stiffness, basis).tocsr()
    top = _EdgeQuadrature(mesh, top_f, nv)
    wall = _EdgeQuadrature(mesh, wall_f, nv)
    r_top = top.x[0]
    Ms = top.matrix(r_top, basis.N)
    fm = top.vector(r_top**2, basis.N)
    z = wall.x[1] - z_cg
    # ∂Ψ/∂n = z n_r − r n_z on the wall (z from the c.g.), ∂Ψ/∂z = −r on the lid; weight r.
    fpsi = top.vector(-r_top * r_top, basis.N) + wall.vector(
        (z * wall.n[0] - wall.x[0] * wall.n[1]) * wall.x[0], basis.N
    )

    S = np.flatnonzero(on_top & ~on_axis)
    S = S[np.argsort(x[0, S])]
    I = np.flatnonzero(~on_top & ~on_axis)
    KI = K[I]
    KII = KI[:, I].tocsc()
    KIS = KI[:, S]
    KSI = KIS.T.tocsr()
    KSS = K[S][:, S].toarray()
    lu = scipy.sparse.linalg.splu(KII)
    # A few right-hand sides at a time, and sparse products rather than dense
    # BLAS-3: threaded BLAS on a busy machine costs ten times the work itself.
    dense = KIS.toarray()
    X = np.empty_like(dense)
    for k in range(0, dense.shape[1], 8):
        X[:, k : k + 8] = lu.solve(np.asfortranarray(dense[:, k : k + 8]))
    schur = KSS - KSI @ X
    schur = 0.5 * (schur + schur.T)
    MSS = Ms[S][:, S].toarray()
    kappa, vec = scipy.linalg.eigh(schur, MSS)
    # Ψ: the full Neumann problem, by the same elimination.
    yI = lu.solve(fpsi[I])
    psiS = scipy.linalg.solve(schur, fpsi[S] - KSI @ yI, assume_a="pos")
    psiI = lu.solve(fpsi[I] - KIS @ psiS)
    lid = float(fpsi[S] @ psiS + fpsi[I] @ psiI)
    # eigh scales the modes to N_n = 1; S is sorted by r, so the contact line is last.
    F = vec * np.where(vec[-1, :] < 0.0, -1.0, 1.0)
    norm = np.einsum("in,ij,jn->n", F, MSS, F)
    moment = (fm[S] @ F) / norm
    pitch = (psiS @ MSS @ F) / norm
    return Solution(
        kappa=kappa,
        norm=norm,
        moment=moment,
        pitch=pitch,
        wall=F[-1, :],
        lid=lid,
        elements=mesh.t.shape[1],
        dofs=basis.N,
        surface_r=x[0, S],
        surface_modes=F.T,
    )
