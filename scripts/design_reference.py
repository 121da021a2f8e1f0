#!/usr/bin/env python3
"""Independent reference for the gain design of the free-hub laws (Eq. 71 and Eq. 72): the
gains that maximize the certified decay rate alpha = -max Re s over all closed-loop poles s,
within boxes, found by solving the coalescence conditions of the optimum directly.

The model is the linear hybrid PDE slewlab discretizes, in other unknowns, twice over:

  * Ritz: the hub angle theta and the beam's deflection in the hub frame written as a Ritz
    series whose curvature is a Legendre series, w''(s) = sum_j a_j P_j(2 s/l - 1), so that
    the clamp w(0) = w'(0) = 0 is built in and EI int w''^2 is diagonal; Gauss quadrature,
    exact for these polynomials, for the mass integrals; Kelvin-Voigt damping C = eta K
    (as scripts/sampled_reference.py). Two sizes, 16 and 24 terms.
  * Exact: the Laplace-domain solution of the beam PDE. With u = w + x theta the absolute
    deflection and D = EI (1 + eta s), rhoA s^2 u + D u'''' = 0 on the beam, u(l0) = l0,
    u'(l0) = 1 per unit theta, u'' = u''' = 0 at the tip. The Krylov functions, summed as
    power series in (mu l)^4 = -rhoA s^2 l^4 / D (entire in s), give u''(l0) and u'''(l0),
    and the root torque per unit hub angle is Z(s) = T/theta = D (l0 u'''(l0) - u''(l0))
    (= s^2 int rhoA x u dx, the rate of the beam's angular momentum). The hub obeys
    (I_r s^2 + Z) theta = tau, so G_theta = 1/(I_r s^2 + Z) and G_T = 1 - I_r s^2 G_theta.

The Ritz model gives Z as the Schur complement of its beam block,
Z(s) = s^2 J - s^4 m^T (s^2 M_bb + (1 + eta s) K_bb)^-1 m, with the hub row of the full
mass matrix, so that T = tau - I_r thetaddot holds by construction.

The loops. Eq. 71, tau = -(1/a)[c theta + k thetadot + (b - a) T], has the algebraic loop
T = tau - I_r thetaddot; eliminated, b tau = (b - a) I_r thetaddot - c theta - k thetadot,
and the closed-loop poles are the zeros of the entire function

    R71(s) = c + k s + b Z(s) + a I_r s^2       (= F(s) / G_theta(s), F the brief's F),

linear in (c, k, b). Eq. 72 replaces k s by k1 s/(1 + s T_f); with the filter state the
poles are the zeros of R72(s) = (1 + s T_f)(c + b Z(s) + a I_r s^2) + k1 s. The full pole
set, for the global checks, comes from the Ritz pencil of the closed loop in first-order
form, (A, B) with B = diag(I, M_cl[, 1]) by scipy's QZ (no inverse of the ill-conditioned
mass matrix), in diagonally rescaled coordinates.

The search, per problem:
  1. A global scan: a grid over the box (Ritz-16 QZ), Nelder-Mead from the best few local
     grid maxima. It stalls near non-Lipschitz optima, so it is only a lower bound and a
     source of starting guesses.
  2. Active-set enumeration: with k free parameters, every structure whose conditions fix
     it - a real root of multiplicity m plus p complex pairs with the same real part,
     m - 1 + p = k - and the same with one parameter held at each of its bounds. Each is
     solved as a square system (scipy root, hybr, then Newton) in (params, s0, omega_j):
     R^(i)(s0) = 0 for i < m, R(s0 + i omega_j) = 0; derivatives in s by the Cauchy integral
     (trapezoid rule on a circle, spectrally accurate). A candidate counts only if it is in
     the box and every other pole lies strictly left of s0 (the QZ poles, refined as below).
     The best is the optimum; it must beat the scan.
  3. Neighbourhood: alpha at p (1 + delta u) for random and coordinate directions u
     (into the box where a bound is active), delta = 1e-9 .. 1e-3. A local maximum loses
     alpha in every direction; the loss scales like delta at a vertex (simple roots) and
     like delta^(1/3) in generic directions at a triple root. Near the active roots alpha
     is evaluated not by QZ (a triple root is split by ~eps^(1/3) there) but by the roots of
     the Taylor polynomial of the exact R on a disk around each active root.
  4. Fragility: alpha lost when all the problem's parameters are multiplied by (1 + 1e-6)
     and (1 + 1e-3), and when they are rounded to 10 significant digits.

Own error: the optimum is solved with Z from Ritz-16, Ritz-24 and the exact solution; the
table gives Ritz-24 and the largest differences, |16 - 24| (the reference's own error) and
|24 - exact| (the cross-check between independent discretizations).

None of slewlab's code is used: not its elements, its modal closed forms, its loop algebra
or its optimizer.

Usage: scripts/design_reference.py   (needs numpy and scipy; about a minute on 2 cores)
"""
import itertools
import numpy as np
from numpy.polynomial import legendre as leg
from scipy.linalg import eig
from scipy.optimize import minimize, root

PLANT = dict(Ir=0.25, l0=0.1, l=1.0, EI=0.045, rhoA=0.2, eta=0.005)
A_LAW = 1.0
B_FIXED = 21.0


# ---------------------------------------------------------------------------------------
# The plant: Ritz model and exact transfer function.

def ritz(n, p=PLANT):
    """M, K over (theta, a_0..a_{n-1})."""
    L, l0, rhoA, EI = p["l"], p["l0"], p["rhoA"], p["EI"]
    x, wq = leg.leggauss(n + 8)
    s = L * (x + 1) / 2
    ws = L * wq / 2
    phi = np.zeros((n, len(x)))
    for j in range(n):
        c = np.zeros(j + 1)
        c[j] = 1.0
        c2 = leg.legint(c, m=2, lbnd=-1) * (L / 2) ** 2
        phi[j] = leg.legval(x, c2)
    m = np.zeros((n + 1, n + 1))
    m[0, 0] = p["Ir"] + rhoA * ((l0 + L) ** 3 - l0 ** 3) / 3
    m[0, 1:] = m[1:, 0] = rhoA * (phi * (l0 + s)) @ ws
    m[1:, 1:] = rhoA * (phi * ws) @ phi.T
    k = np.zeros((n + 1, n + 1))
    for j in range(n):
        k[1 + j, 1 + j] = EI * (L / 2) * 2 / (2 * j + 1)
    return m, k


class Ritz:
    def __init__(self, n, p=PLANT):
        self.n, self.p = n, p
        self.m, self.k = ritz(n, p)
        self.J = self.m[0, 0] - p["Ir"]
        self.mv = self.m[1:, 0]
        self.mb, self.kb = self.m[1:, 1:], self.k[1:, 1:]

    def Z(self, s):
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        pb = s[:, None, None] ** 2 * self.mb + (1 + self.p["eta"] * s)[:, None, None] * self.kb
        y = np.linalg.solve(pb, np.broadcast_to(self.mv, (len(s), self.n))[..., None])[..., 0]
        return s ** 2 * self.J - s ** 4 * (y @ self.mv)

    def _scaled(self, M, C, K):
        d = 1 / np.sqrt(np.diag(K).copy())
        d[0] = 1 / np.sqrt(M[0, 0])
        return d, d[:, None] * M * d, d[:, None] * C * d, d[:, None] * K * d

    def poles(self, law, q):
        """All closed-loop poles from the QZ of the first-order pencil."""
        p = self.p
        N = self.n + 1
        if law == 71:
            c, kk, b = q
            M = self.m.copy()
            M[0, 0] -= (b - A_LAW) * p["Ir"] / b
            C = p["eta"] * self.k
            C[0, 0] += kk / b
            K = self.k.copy()
            K[0, 0] += c / b
            d, M, C, K = self._scaled(M, C, K)
            A = np.block([[np.zeros((N, N)), np.eye(N)], [-K, -C]])
            B = np.block([[np.eye(N), np.zeros((N, N))], [np.zeros((N, N)), M]])
        else:
            c, k1, tf = q
            b = B_FIXED
            M = self.m.copy()
            M[0, 0] -= (b - A_LAW) * p["Ir"] / b
            C = p["eta"] * self.k
            K = self.k.copy()
            K[0, 0] += c / b
            d, M, C, K = self._scaled(M, C, K)
            A = np.zeros((2 * N + 1, 2 * N + 1))
            B = np.eye(2 * N + 1)
            A[:N, N:2 * N] = np.eye(N)
            A[N:2 * N, :N] = -K
            A[N:2 * N, N:2 * N] = -C
            A[N, 2 * N] = -d[0] / b
            A[2 * N, N] = k1 * d[0]
            A[2 * N, 2 * N] = -1.0
            B[N:2 * N, N:2 * N] = M
            B[2 * N, 2 * N] = tf
        ev = eig(A, B, right=False)
        ev = ev[np.isfinite(ev)]
        return ev[np.argsort(-ev.real, kind="stable")]


def z_exact(s, p=PLANT):
    """T/theta for the PDE with the hub angle prescribed (Krylov functions as series)."""
    with np.errstate(all="ignore"):  # a candidate may wander onto D = 0; it is then rejected
        return _z_exact(np.atleast_1d(np.asarray(s, dtype=complex)), p)


def _z_exact(s, p):
    L, l0 = p["l"], p["l0"]
    D = p["EI"] * (1 + p["eta"] * s)
    z4 = -p["rhoA"] * s ** 2 / D * L ** 4
    S = np.zeros_like(z4)
    T = np.zeros_like(z4)
    U = np.zeros_like(z4)
    V = np.zeros_like(z4)
    t = np.ones_like(z4)  # z^(4j) / (4j)!
    for j in range(45):  # S, T/z, U/z^2, V/z^3, each a series in z^4
        S += t
        T += t / (4 * j + 1)
        U += t / ((4 * j + 1) * (4 * j + 2))
        V += t / ((4 * j + 1) * (4 * j + 2) * (4 * j + 3))
        t = t * z4 / ((4 * j + 1) * (4 * j + 2) * (4 * j + 3) * (4 * j + 4))
    mu4 = z4 / L ** 4
    Sv, Tv, Uv, Vv = S, L * T, L ** 2 * U, L ** 3 * V  # S, T/mu, U/mu^2, V/mu^3 at xi = l
    # u = l0 S + T/mu + C U/mu^2 + E V/mu^3; u''(l) = u'''(l) = 0 fixes C = u''(l0), E = u'''(l0).
    r1 = -(l0 * mu4 * Uv + mu4 * Vv)
    r2 = -(l0 * mu4 * Tv + mu4 * Uv)
    a11, a12, a21, a22 = Sv, Tv, mu4 * Vv, Sv
    det = a11 * a22 - a12 * a21
    Cc = (r1 * a22 - a12 * r2) / det
    Ee = (a11 * r2 - a21 * r1) / det
    return D * (l0 * Ee - Cc)


def charfun(law, s, q, Z):
    """R71 or R72: the closed-loop poles are its zeros."""
    Ir = PLANT["Ir"]
    if law == 71:
        c, k, b = q
        return c + k * s + b * Z(s) + A_LAW * Ir * s ** 2
    c, k1, tf = q
    return (1 + s * tf) * (c + B_FIXED * Z(s) + A_LAW * Ir * s ** 2) + k1 * s


NC = 64
TH = 2 * np.pi * np.arange(NC) / NC
EJ = np.exp(1j * TH)


def taylor(f, s0, r, q):
    """Taylor coefficients f^(j)(s0)/j!, j = 0..q, by the Cauchy integral on |s - s0| = r."""
    v = f(s0 + r * EJ)
    return np.array([np.mean(v * EJ ** (-j)) / r ** j for j in range(q + 1)])


def local_roots(f, s0, r, keep):
    """Zeros of f within |s - s0| < keep (keep < r), as roots of its Taylor polynomial."""
    co = taylor(f, s0, r, 30) * r ** np.arange(31)
    t = np.roots(co[::-1])
    t = t[np.abs(t) < keep / r]
    return s0 + r * t


# ---------------------------------------------------------------------------------------
# Problems, structures, solving.

PROBLEMS = [
    dict(name="1: Eq. 71, a = 1, b = 21, free (c, k)", law=71, names=("c", "k"),
         lo=(0.01, 0.01), hi=(3.0, 3.0), full=lambda x: (x[0], x[1], B_FIXED)),
    dict(name="2: Eq. 71, a = 1, free (c, k, b)", law=71, names=("c", "k", "b"),
         lo=(0.01, 0.01, 1.0), hi=(3.0, 3.0, 60.0), full=lambda x: tuple(x)),
    dict(name="3: Eq. 72, a = 1, b = 21, free (c, k1, T_f)", law=72, names=("c", "k1", "T_f"),
         lo=(0.01, 0.01, 0.01), hi=(3.0, 3.0, 5.0), full=lambda x: tuple(x)),
]


def structures(k):
    """(multiplicity of the real root, number of pairs) with m - 1 + p = k."""
    return [(m, k + 1 - m) for m in range(k + 1, 0, -1)]


def describe(m, npair, fixed, names, lo):
    words = {1: "simple real root", 2: "double real root", 3: "triple real root",
             4: "quadruple real root"}
    s = words.get(m, f"{m}-fold real root")
    if npair:
        s += f" + {npair} complex pair{'s' if npair > 1 else ''} at the same Re"
    for j, v in fixed.items():
        s += f", {names[j]} at its {'lower' if v == lo[j] else 'upper'} bound {v:g}"
    return s


class Structure:
    """The square system for one active set: unknowns (free params, s0, omega_1..)."""

    def __init__(self, prob, m, npair, fixed, Z):
        self.prob, self.m, self.npair, self.fixed, self.Z = prob, m, npair, dict(fixed), Z
        nparam = len(prob["names"])
        self.free = [j for j in range(nparam) if j not in self.fixed]

    def params(self, x):
        p = np.zeros(len(self.prob["names"]))
        for j, v in self.fixed.items():
            p[j] = v
        p[self.free] = x[:len(self.free)]
        return p

    def unpack(self, x):
        nf = len(self.free)
        return self.params(x), x[nf], x[nf + 1:]

    def resid(self, x):
        p, s0, om = self.unpack(x)
        q = self.prob["full"](p)
        f = lambda s: charfun(self.prob["law"], s, q, self.Z)
        eqs = []
        if self.m == 1:
            eqs.append(f(np.array([s0]))[0].real)
        else:
            co = taylor(f, s0, 0.3, self.m - 1)
            eqs += list(co.real)
        if len(om):
            v = f(s0 + 1j * np.asarray(om))
            for z in v:
                eqs += [z.real, z.imag]
        return np.array(eqs)

    def solve(self, x0):
        try:
            sol = root(self.resid, x0, method="hybr", options=dict(xtol=1e-15, maxfev=4000))
        except Exception:
            return None
        x = sol.x
        for _ in range(3):  # Newton polish, central-difference Jacobian
            r0 = self.resid(x)
            n = len(x)
            jac = np.zeros((n, n))
            for i in range(n):
                h = 1e-6 * max(1.0, abs(x[i]))
                e = np.zeros(n)
                e[i] = h
                jac[:, i] = (self.resid(x + e) - self.resid(x - e)) / (2 * h)
            try:
                dx = np.linalg.solve(jac, -r0)
            except np.linalg.LinAlgError:
                break
            if not np.all(np.isfinite(dx)):
                break
            x = x + dx
        if not np.all(np.isfinite(x)) or np.abs(self.resid(x)).max() > 1e-11:
            return None
        return x


class Evaluator:
    """alpha with the active roots computed from the exact R on disks around them."""

    def __init__(self, prob, ritz_model, centers):
        self.prob, self.rm = prob, ritz_model
        self.centers = list(centers)  # s0 (real) and s0 + i omega (upper pairs)
        sep = [abs(a - b) for a, b in itertools.combinations(
            self.centers + [np.conj(z) for z in self.centers if abs(z.imag) > 0], 2)]
        sep = [x for x in sep if x > 1e-9]
        self.keep = min([0.3] + [0.45 * x for x in sep])
        self.r = 1.5 * self.keep

    def all_poles(self, p):
        q = self.prob["full"](p)
        f = lambda s: charfun(self.prob["law"], s, q, z_exact)
        ev = self.rm.poles(self.prob["law"], q)
        out = ev.copy()
        local = []
        mismatch = False
        for z in self.centers:
            zs = [z] if abs(z.imag) == 0 else [z, np.conj(z)]
            inside = np.zeros(len(out), bool)
            for w in zs:
                inside |= np.abs(out - w) < self.keep
            rts = local_roots(f, z, self.r, self.keep)
            if abs(z.imag) == 0:
                rts = np.where(np.abs(rts.imag) < 1e-12, rts.real, rts)
                got = list(rts)
            else:
                got = list(rts) + list(np.conj(rts))
            if len(got) != inside.sum():
                mismatch = True
            local += got
            out = out[~inside]
        allp = np.concatenate([out, np.array(local, dtype=complex)])
        return allp[np.argsort(-allp.real, kind="stable")], mismatch

    def alpha(self, p):
        ps, mm = self.all_poles(p)
        return -ps.real.max(), mm


# ---------------------------------------------------------------------------------------
# Global scan (lower bound and starting guesses).

def scan(prob, rm):
    law, lo, hi = prob["law"], np.array(prob["lo"]), np.array(prob["hi"])
    nparam = len(lo)

    def alpha(x):
        if np.any(x < lo) or np.any(x > hi):
            return -1e3 + 0 * x[0]
        return -rm.poles(law, prob["full"](x)).real.max()

    axes = [np.linspace(lo[0], hi[0], 16 if nparam == 3 else 30),
            np.linspace(lo[1], hi[1], 16 if nparam == 3 else 30)]
    if nparam == 3:
        axes.append(np.geomspace(lo[2], hi[2], 12))
    grid = np.array([[alpha(np.array(x)) for x in itertools.product(*axes)]]).reshape(
        [len(a) for a in axes])
    # local maxima of the grid (against all neighbours), best first
    cand = []
    for idx in itertools.product(*[range(len(a)) for a in axes]):
        v = grid[idx]
        nb = [grid[tuple(np.clip(np.array(idx) + np.array(dlt), 0, np.array(grid.shape) - 1))]
              for dlt in itertools.product(*[(-1, 0, 1)] * nparam)]
        if v >= max(nb):
            cand.append((v, np.array([axes[i][idx[i]] for i in range(nparam)])))
    cand.sort(key=lambda t: -t[0])
    best = None
    for v, x in cand[:3]:
        for _ in range(2):
            r = minimize(lambda y: -alpha(y), x, method="Nelder-Mead",
                         options=dict(xatol=1e-10, fatol=1e-12, maxiter=700 * nparam))
            x = np.clip(r.x, lo, hi)
        a = alpha(x)
        if best is None or a > best[0]:
            best = (a, x)
    return best, len(cand)


def guesses(prob, rm, x_nm, a_nm):
    """Starting omegas: Im of the upper poles near the rightmost, by increasing Re distance."""
    ev = rm.poles(prob["law"], prob["full"](x_nm))
    up = ev[(ev.imag > 0.05) & (ev.real > -a_nm - 1.0)]
    up = up[np.argsort(-up.real)]
    om = [z.imag for z in up]
    if not om:
        om = [0.5, 11.0]
    return om


def candidates(prob, x_nm, a_nm, rm):
    names, lo, hi = prob["names"], prob["lo"], prob["hi"]
    nparam = len(names)
    oms = guesses(prob, rm, x_nm, a_nm)
    sets = [{}]
    for j in range(nparam):
        sets += [{j: lo[j]}, {j: hi[j]}]
    out = []
    attempts = 0
    for fixed in sets:
        kfree = nparam - len(fixed)
        for m, npair in structures(kfree):
            st = Structure(prob, m, npair, fixed, z_exact)
            free = st.free
            tried = []
            for combo in itertools.combinations(oms[:4], npair):
                x0 = np.concatenate([np.clip(x_nm[free], np.array(lo)[free], np.array(hi)[free]),
                                     [-a_nm], sorted(combo)])
                for x0v in (x0, x0 * np.concatenate([np.ones(len(free)), [1.08], np.ones(npair)])):
                    attempts += 1
                    x = st.solve(x0v)
                    if x is None:
                        continue
                    if any(np.allclose(x, t, rtol=1e-8, atol=1e-10) for t in tried):
                        continue
                    tried.append(x)
                    out.append((m, npair, fixed, x))
    return out, attempts


def check_candidate(prob, m, npair, fixed, x, rm):
    st = Structure(prob, m, npair, fixed, z_exact)
    p, s0, om = st.unpack(x)
    lo, hi = np.array(prob["lo"]), np.array(prob["hi"])
    if np.any(p < lo - 1e-12) or np.any(p > hi + 1e-12):
        return None, "out of the box"
    if npair and (np.any(om < 1e-3) or (npair > 1 and np.min(np.diff(np.sort(om))) < 1e-3)):
        return None, "degenerate pairs"
    ev = Evaluator(prob, rm, [complex(s0)] + [complex(s0, w) for w in om])
    ps, mm = ev.all_poles(p)
    others = remove_active(ps, s0, om, m)
    gap = s0 - others.real.max()
    if gap <= 1e-9:
        return None, f"another pole is right of s0 (gap {gap:.3e})"
    return dict(p=p, s0=s0, om=om, gap=gap, poles=ps, others=others, mismatch=mm), "ok"


def remove_active(ps, s0, om, m):
    ps = list(ps)
    for _ in range(m):
        i = int(np.argmin([abs(z - s0) for z in ps]))
        ps.pop(i)
    for w in om:
        for z in (complex(s0, w), complex(s0, -w)):
            i = int(np.argmin([abs(y - z) for y in ps]))
            ps.pop(i)
    return np.array(ps)


# ---------------------------------------------------------------------------------------

def neighbourhood(prob, ev, p, alpha0, active_bounds, rng):
    nparam = len(p)
    dirs = [np.eye(nparam)[i] * sg for i in range(nparam) for sg in (1, -1)]
    dirs += list(rng.standard_normal((40, nparam)))
    dirs = [d / np.linalg.norm(d) for d in dirs]
    for j, side in active_bounds.items():  # only into the box: side +1 up, -1 down
        for d in dirs:
            d[j] = side * abs(d[j])
    rows = []
    anymm = False
    for delta in (1e-9, 1e-7, 1e-5, 1e-3):
        loss = []
        for d in dirs:
            a, mm = ev.alpha(p * (1 + delta * d))
            anymm |= mm
            loss.append(alpha0 - a)
        loss = np.array(loss)
        rows.append((delta, loss.min(), np.median(loss), loss.max()))
    return rows, anymm


def main():
    rng = np.random.default_rng(7)
    r16, r24 = Ritz(16), Ritz(24)
    for s in (-1.2, -1.25 + 11.3j):
        print(f"Z({s}): exact {complex(z_exact(s)[0]):.15e}, Ritz-24 {complex(r24.Z(s)[0]):.15e}, "
              f"Ritz-16 {complex(r16.Z(s)[0]):.15e}")
    # the Ritz-24 pencil against the exact R at the baseline gains of Eq. 71
    q0 = (0.3, 0.55, B_FIXED)
    ev0 = r24.poles(71, q0)
    f0 = lambda s: charfun(71, s, q0, z_exact)
    steps = [abs(f0(np.array([z]))[0] / taylor(f0, z, 0.05, 1)[1]) for z in ev0[:12]]
    print(f"baseline Eq. 71 (c = 0.3, k = 0.55, b = 21): alpha = {-ev0.real.max():.12f}; Newton step of "
          f"the exact R from each of the 12 rightmost Ritz-24 QZ poles: at most {max(steps):.1e}")
    summary = []
    for prob in PROBLEMS:
        names = prob["names"]
        print("\n" + "=" * 100 + f"\nProblem {prob['name']}; box " + ", ".join(
            f"{n} in [{a:g}, {b:g}]" for n, a, b in zip(names, prob["lo"], prob["hi"])))
        (a_nm, x_nm), nloc = scan(prob, r16)
        print(f"scan (Ritz-16 grid, {nloc} local grid maxima, Nelder-Mead from the best 3): "
              f"alpha = {a_nm:.10f} at " + ", ".join(f"{n} = {v:.10f}" for n, v in zip(names, x_nm)))
        best = None
        cands, attempts = candidates(prob, x_nm, a_nm, r16)
        print(f"active-set candidates (exact Z; {attempts} systems started, {len(cands)} converged):")
        seen = []
        for m, npair, fixed, x in cands:
            res, why = check_candidate(prob, m, npair, fixed, x, r24)
            st = Structure(prob, m, npair, fixed, z_exact)
            p, s0, om = st.unpack(x)
            key = (m, npair, tuple(sorted(fixed.items())), round(s0, 8))
            if key in seen:
                continue
            seen.append(key)
            print(f"  {describe(m, npair, fixed, names, prob['lo']):<78s} alpha = {-s0:.10f} "
                  f"[{', '.join(f'{v:.6g}' for v in p)}]: {why}")
            if res is not None and (best is None or -s0 > -best[1]["s0"]):
                best = ((m, npair, fixed), res)
        if best is None:
            print("  NO FEASIBLE STRUCTURE")
            continue
        (m, npair, fixed), res = best
        structure = describe(m, npair, fixed, names, prob["lo"])
        print(f"optimum: {structure}")
        if -res["s0"] < a_nm - 1e-9:
            print(f"  WARNING: the scan found more ({a_nm}) than the structured optimum")
        # the optimum with each discretization
        x_opt = {}
        for label, Z in (("Ritz-16", r16.Z), ("Ritz-24", r24.Z), ("exact", z_exact)):
            st = Structure(prob, m, npair, fixed, Z)
            x0 = np.concatenate([res["p"][st.free], [res["s0"]], res["om"]])
            x_opt[label] = st.solve(x0)
        st = Structure(prob, m, npair, fixed, z_exact)
        P = {k: st.unpack(v) for k, v in x_opt.items()}
        p, s0, om = P["Ritz-24"]
        alpha = -s0
        d16 = np.concatenate([np.abs(P["Ritz-16"][0] - p) / np.abs(p), [abs(P["Ritz-16"][1] - s0)]])
        dex = np.concatenate([np.abs(P["exact"][0] - p) / np.abs(p), [abs(P["exact"][1] - s0)]])
        print("reference (Ritz-24):")
        for n, v in zip(names, p):
            print(f"  {n:4s} = {float(v)!r}")
        print(f"  alpha = {float(alpha)!r}   (s0 = {float(s0)!r})")
        for w in om:
            print(f"  pair at s0 +- {float(w)!r} i")
        print(f"  |Ritz-16 - Ritz-24|: params (relative) {d16[:-1].max():.2e}, alpha {d16[-1]:.2e}")
        print(f"  |exact - Ritz-24|:   params (relative) {dex[:-1].max():.2e}, alpha {dex[-1]:.2e}")
        print(f"  residual of the conditions, exact Z at the Ritz-24 solution: "
              f"{np.abs(st.resid(x_opt['Ritz-24'])).max():.2e}")
        act = {j: (1 if v == prob["lo"][j] else -1) for j, v in fixed.items()}
        inner = [n for j, n in enumerate(names) if j not in fixed]
        print(f"  active bounds: {', '.join(f'{names[j]} = {v:g}' for j, v in fixed.items()) or 'none'}"
              f"; {', '.join(inner)} interior")
        ev = Evaluator(prob, r24, [complex(s0)] + [complex(s0, w) for w in om])
        ps, mm = ev.all_poles(p)
        others = remove_active(ps, s0, om, m)
        print(f"  rightmost poles: s0 = {s0:.12f} (x{m})" +
              "".join(f", {s0:.12f} +- {w:.12f}i" for w in om))
        shown = [z for z in others if z.imag >= -1e-12][:5]
        print("  next: " + ", ".join(f"{z.real:.9f}{'' if abs(z.imag) < 1e-12 else f' +- {abs(z.imag):.9f}i'}"
                                     for z in shown))
        print(f"  gap to the next pole: {s0 - others.real.max():.6e}  (all other poles have Re s < s0)")
        a0, _ = ev.alpha(p)
        print(f"  alpha at p* re-evaluated from the local roots: {a0:.12f} (|difference from -s0| "
              f"{abs(a0 - alpha):.1e}: the floor of a pole evaluation at this structure)")
        if m == 1 and npair == len(p):
            # vertex: 0 in the convex hull of the gradients of the active real parts
            q = prob["full"](p)
            grads = []
            f = lambda s: charfun(prob["law"], s, q, z_exact)
            for lam in [complex(s0)] + [complex(s0, w) for w in om]:
                dR = taylor(f, lam, 0.1, 1)[1]
                g = []
                for j in range(len(p)):
                    e = np.zeros(len(p))
                    h = 1e-6 * p[j]
                    e[j] = h
                    dp = (charfun(prob["law"], lam, prob["full"](p + e), z_exact)
                          - charfun(prob["law"], lam, prob["full"](p - e), z_exact)) / (2 * h)
                    g.append((-dp / dR)[0].real)
                grads.append(g)
            G = np.array(grads).T
            w = np.linalg.solve(np.vstack([G, np.ones(len(grads))]), np.r_[np.zeros(len(p)), 1])
            print(f"  vertex check: gradients of Re(active roots) wrt ({', '.join(names)}) " +
                  "; ".join("(" + ", ".join(f"{v:+.4f}" for v in gg) + ")" for gg in grads) +
                  f"; convex weights giving 0: {', '.join(f'{v:.4f}' for v in w)} "
                  f"({'all positive: strict local maximum' if np.all(w > 0) else 'NOT all positive'})")
        rows, anymm = neighbourhood(prob, ev, p, alpha, act, rng)
        print("  neighbourhood, alpha* - alpha(p (1 + delta u)) over 46 directions u"
              + (" (into the box)" if act else "") + ":")
        for dl, lmin, lmed, lmax in rows:
            print(f"    delta {dl:.0e}: min {lmin:+.3e}  median {lmed:+.3e}  max {lmax:+.3e}")
        e_med = np.log(rows[-1][2] / rows[1][2]) / np.log(rows[-1][0] / rows[1][0])
        e_min = np.log(rows[-1][1] / rows[1][1]) / np.log(rows[-1][0] / rows[1][0]) \
            if rows[1][1] > 0 and rows[-1][1] > 0 else float("nan")
        print(f"    loss ~ delta^e: median e = {e_med:.3f}, smallest-loss e = {e_min:.3f}"
              f"; {'local maximum (every direction loses)' if min(r[1] for r in rows) > 0 else 'NOT a strict local maximum'}"
              + ("; (a disk's root count differed from QZ's: Taylor roots used)" if anymm else ""))
        frag = []
        for dl in (1e-6, 1e-3):
            a, _ = ev.alpha(p * (1 + dl))
            frag.append(alpha - a)
            print(f"  fragility: ({', '.join(names)}) x (1 + {dl:g}): alpha = {a:.12f}, lost {alpha - a:.3e}")
        pr = np.array([float(f"{v:.10g}") for v in p])
        a10, _ = ev.alpha(pr)
        print(f"  parameters rounded to 10 significant digits: alpha lost {alpha - a10:.3e}")
        if act:
            # is the bound really binding: the same structure just outside it
            for j, v in fixed.items():
                for sg in (-1, 1):
                    fx = dict(fixed)
                    fx[j] = v * (1 + sg * 1e-3)
                    st2 = Structure(prob, m, npair, fx, z_exact)
                    x2 = st2.solve(np.concatenate([p[st2.free], [s0], om]))
                    if x2 is not None:
                        print(f"  same structure with {names[j]} = {fx[j]:.6g}: alpha = {-st2.unpack(x2)[1]:.10f}")
        summary.append((prob["name"], names, p, alpha, structure, act, frag, d16, dex, a_nm))
    print("\n" + "=" * 100 + "\nSUMMARY (Ritz-24 reference; differences are max relative param / absolute alpha)")
    for name, names, p, alpha, structure, act, frag, d16, dex, a_nm in summary:
        print(f"Problem {name}")
        print("  " + ", ".join(f"{n} = {float(v)!r}" for n, v in zip(names, p)))
        print(f"  alpha = {float(alpha)!r}   (scan alone reached {a_nm:.10f})")
        bounds = [f"{names[j]} = {p[j]:g} ({'lower' if act[j] > 0 else 'upper'})" for j in act]
        print(f"  active bounds: {', '.join(bounds) or 'none'}")
        print(f"  structure: {structure}")
        print(f"  fragility: x(1+1e-6) loses {frag[0]:.3e}, x(1+1e-3) loses {frag[1]:.3e}")
        print(f"  own error |16 - 24|: {d16[:-1].max():.1e} / {d16[-1]:.1e};  "
              f"|exact - 24|: {dex[:-1].max():.1e} / {dex[-1]:.1e}")


if __name__ == "__main__":
    main()
