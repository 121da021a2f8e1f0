#!/usr/bin/env python3
"""The peer baseline of issue 5: slewlab's fig4 model in numpy/scipy.sparse.

Same model and method as `slewlab bench --integrator newmark`: the benchmark hub and
Hermite-cubic beam on the graded mesh (grading 0.25), consistent mass, Kelvin-Voigt damping,
Eq. 71 with the paper's gains, and one monolithic Newmark average-acceleration solve per step
for (qddot_free, thetaddot, tau), with the algebraic loop T = tau - I_r thetaddot closed
implicitly. The step matrix is factored once with scipy.sparse.linalg.splu (SuperLU); each step
is then a sparse product and a triangular solve.

    pip install numpy scipy
    python3 benches/peers/scipy_newmark.py --elements 4096 --steps 1000

prints the median time per step over 5 repetitions and theta after the run. Run it next to
`slewlab bench --integrator newmark --elements 4096 --steps 1000`.

The thetas after 1000 steps agree to 1e-11 at N = 64 and 1.8e-9 at N = 256 (`--expect-theta`
checks 5e-9 when given). Beyond, this script's product with the assembled stiffness loses
about eps N^4: theta after 500 steps is off by 1.7e-8 at N = 1024 and 3e-6 at N = 4096. slewlab's element-curvature forces
hold theta to 1e-10 at every N.
"""
import argparse
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def element_matrices(rho_a, ei, h):
    c = rho_a * h / 420.0
    m = c * np.array([
        [156, 22 * h, 54, -13 * h],
        [22 * h, 4 * h * h, 13 * h, -3 * h * h],
        [54, 13 * h, 156, -22 * h],
        [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
    ])
    k = ei / h**3 * np.array([
        [12, 6 * h, -12, 6 * h],
        [6 * h, 4 * h * h, -6 * h, 2 * h * h],
        [-12, -6 * h, 12, -6 * h],
        [6 * h, 2 * h * h, -6 * h, 4 * h * h],
    ])
    return m, k


def build(n, grading=0.25):
    ir, l0, length, ei, rho_a = 0.25, 0.1, 1.0, 0.045, 0.2
    s = np.arange(n + 1) / n
    x = l0 + length * (grading * s + (1 - grading) * s**2)
    dofs = 2 * (n + 1)
    rows, cols, mv, kv = [], [], [], []
    for e in range(n):
        me, ke = element_matrices(rho_a, ei, x[e + 1] - x[e])
        idx = np.arange(2 * e, 2 * e + 4)
        rows.append(np.repeat(idx, 4))
        cols.append(np.tile(idx, 4))
        mv.append(me.ravel())
        kv.append(ke.ravel())
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    m = sp.csr_matrix((np.concatenate(mv), (rows, cols)), shape=(dofs, dofs))
    k = sp.csr_matrix((np.concatenate(kv), (rows, cols)), shape=(dofs, dofs))
    r = np.zeros(dofs)
    r[0::2], r[1::2] = x, 1.0
    return dict(ir=ir, m=m, k=k, r=r, dofs=dofs)


def run(n, steps, dt=1e-3, eta=0.005):
    p = build(n)
    a, b, c, kgain = 1.0, 21.0, 0.3, 0.55
    d_theta, d_rate, d_t = -c / a, -kgain / a, -(b - a) / a
    ir = p["ir"]
    m, k, r = p["m"], p["k"], p["r"]
    mr = m @ r
    i_beam = r @ mr
    free = np.arange(2, p["dofs"])
    nf = free.size
    mff, kff = m[free][:, free], k[free][:, free]
    cv, cu = 0.5 * dt, 0.25 * dt * dt
    # Unknowns (qddot_free, thetaddot, tau): beam rows, hub row, law row.
    top = sp.hstack([mff + (cv * eta + cu) * kff, sp.csr_matrix(mr[free][:, None]), sp.csr_matrix((nf, 1))])
    hub = sp.hstack([sp.csr_matrix(mr[free][None, :]), sp.csr_matrix([[ir + i_beam, -1.0]])])
    law = sp.hstack([sp.csr_matrix((1, nf)), sp.csr_matrix([[d_t * ir - d_theta * cu - d_rate * cv, 1.0 - d_t]])])
    lu = spla.splu(sp.vstack([top, hub, law]).tocsc())
    # Consistent start: the same equations with dt = 0.
    top0 = sp.hstack([mff, sp.csr_matrix(mr[free][:, None]), sp.csr_matrix((nf, 1))])
    law0 = sp.hstack([sp.csr_matrix((1, nf)), sp.csr_matrix([[d_t * ir, 1.0 - d_t]])])
    lu0 = spla.splu(sp.vstack([top0, hub, law0]).tocsc())
    q, qd = np.zeros(nf), np.zeros(nf)
    th, thd = -np.pi / 3, 0.0
    z = lu0.solve(np.concatenate([np.zeros(nf), [0.0], [d_theta * th + d_rate * thd]]))
    qdd, thdd = z[:nf], z[nf]
    rhs = np.empty(nf + 2)
    t0 = time.perf_counter()
    for _ in range(steps):
        qp = q + dt * qd + 0.25 * dt * dt * qdd
        qdp = qd + 0.5 * dt * qdd
        thp = th + dt * thd + 0.25 * dt * dt * thdd
        thdp = thd + 0.5 * dt * thdd
        rhs[:nf] = -(kff @ (qp + eta * qdp))
        rhs[nf] = 0.0
        rhs[nf + 1] = d_theta * thp + d_rate * thdp
        z = lu.solve(rhs)
        qdd, thdd = z[:nf], z[nf]
        q, qd = qp + cu * qdd, qdp + cv * qdd
        th, thd = thp + cu * thdd, thdp + cv * thdd
    return (time.perf_counter() - t0) / steps, th


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--elements", type=int, default=4096)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--expect-theta", type=float, default=None)
    args = ap.parse_args()
    times, theta = [], None
    for _ in range(args.repeat):
        t, theta = run(args.elements, args.steps)
        times.append(t)
    med = float(np.median(times))
    print(f"scipy.sparse Newmark, N = {args.elements}, {args.steps} steps: median {med * 1e6:.1f} us/step; theta = {theta:.15e}")
    if args.expect_theta is not None:
        assert abs(theta - args.expect_theta) < 5e-9, f"theta {theta} differs from {args.expect_theta}"
        print("theta agrees with slewlab")


if __name__ == "__main__":
    main()
