#!/usr/bin/python3
"""Independent numpy reference for the numbers test_eval checks on the evo pair.

Written separately from the C++ (host/src/eval): different association code,
rotation from Horn's quaternion method besides an SVD Umeyama, posyaw by a
scan over yaw instead of the closed form, relative error with 4x4 matrices.
Run at development time:
  /usr/bin/python3 tests/unit/eval/reference_eval.py GT EST
"""
import sys
from decimal import Decimal

import numpy as np


def load(path):
    rows = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith('#'):
                continue
            if ',' in line:  # EuRoC: t_ns, p, q(w x y z)
                v = [x.strip() for x in line.split(',')]
                t = int(v[0])
                p = [float(x) for x in v[1:4]]
                w, x, y, z = (float(c) for c in v[4:8])
            else:  # TUM: t_s p q(x y z w)
                v = line.split()
                t = int(Decimal(v[0]) * 10 ** 9)  # exact ns; a double loses 0.2 us at 1.4e9 s
                p = [float(x) for x in v[1:4]]
                x, y, z, w = (float(c) for c in v[4:8])
            q = np.array([w, x, y, z])
            rows.append((t, p, q / np.linalg.norm(q)))
    t = np.array([r[0] for r in rows], dtype=np.int64)
    p = np.array([r[1] for r in rows])
    q = np.array([r[2] for r in rows])
    return t, p, q


def quat_to_R(q):
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def associate_evo(t_gt, t_es, max_diff=0.01):
    """evo: for each estimate stamp, the nearest gt stamp if within max_diff."""
    pairs = []
    for i, t in enumerate(t_es):
        j = int(np.argmin(np.abs(t_gt - t)))
        if abs(t_gt[j] - t) <= max_diff:
            pairs.append((j, i))
    return pairs


def associate_rpg(t_gt, t_es, max_diff=20000000):
    """rpg: all pairs within max_diff (ns here), closest first, each pose once."""
    cand = []
    for i, t in enumerate(t_es):
        lo, hi = np.searchsorted(t_gt, [t - max_diff, t + max_diff])
        for j in range(max(lo - 1, 0), min(hi + 1, len(t_gt))):
            d = abs(t_gt[j] - t)
            if d < max_diff:
                cand.append((d, i, j))
    cand.sort()
    used_e, used_g, pairs = set(), set(), []
    for d, i, j in cand:
        if i in used_e or j in used_g:
            continue
        used_e.add(i)
        used_g.add(j)
        pairs.append((j, i))
    pairs.sort(key=lambda m: m[1])
    return pairs


def umeyama_svd(gt, es, with_scale):
    mg, me = gt.mean(0), es.mean(0)
    G, E = gt - mg, es - me
    cov = G.T @ E / len(gt)
    U, d, Vt = np.linalg.svd(cov)
    S = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    R = U @ S @ Vt
    s = np.trace(np.diag(d) @ S) / (E ** 2).sum(1).mean() if with_scale else 1.0
    return s, R, mg - s * R @ me


def horn_quaternion(gt, es):
    """Horn 1987: rotation = eigenvector of the largest eigenvalue of N."""
    G, E = gt - gt.mean(0), es - es.mean(0)
    M = E.T @ G  # sum e g^T
    Sxx, Sxy, Sxz = M[0]
    Syx, Syy, Syz = M[1]
    Szx, Szy, Szz = M[2]
    N = np.array([
        [Sxx + Syy + Szz, Syz - Szy, Szx - Sxz, Sxy - Syx],
        [Syz - Szy, Sxx - Syy - Szz, Sxy + Syx, Szx + Sxz],
        [Szx - Sxz, Sxy + Syx, -Sxx + Syy - Szz, Syz + Szy],
        [Sxy - Syx, Szx + Sxz, Syz + Szy, -Sxx - Syy + Szz]])
    w, V = np.linalg.eigh(N)
    R = quat_to_R(V[:, np.argmax(w)])
    return 1.0, R, gt.mean(0) - R @ es.mean(0)


def posyaw_scan(gt, es):
    G, E = gt - gt.mean(0), es - es.mean(0)

    def cost(th):
        c, s = np.cos(th), np.sin(th)
        Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        return ((G - E @ Rz.T) ** 2).sum(), Rz

    ths = np.linspace(-np.pi, np.pi, 3601)
    best = min(ths, key=lambda th: cost(th)[0])
    step = ths[1] - ths[0]
    a, b = best - step, best + step
    for _ in range(80):  # golden-section refinement around the scan minimum
        m1, m2 = a + 0.382 * (b - a), a + 0.618 * (b - a)
        if cost(m1)[0] < cost(m2)[0]:
            b = m2
        else:
            a = m1
    best = 0.5 * (a + b)
    R = cost(best)[1]
    return 1.0, R, gt.mean(0) - R @ es.mean(0)


def ate(pg, qg, pe, qe, s, R, t):
    pa = (s * (R @ pe.T)).T + t
    et = np.linalg.norm(pg - pa, axis=1)
    er = []
    for k in range(len(pg)):
        Re = R @ quat_to_R(qe[k])
        D = Re @ quat_to_R(qg[k]).T
        er.append(np.degrees(np.arccos(np.clip((np.trace(D) - 1) / 2, -1, 1))))
    er = np.array(er)
    return np.sqrt((et ** 2).mean()), np.sqrt((er ** 2).mean())


def T_of(p, q):
    T = np.eye(4)
    T[:3, :3] = quat_to_R(q)
    T[:3, 3] = p
    return T


def rel_error(pg, qg, pe, qe, L, scale=1.0):
    dist = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(pg, axis=0), axis=1))))
    pct, dpm = [], []
    for i in range(len(dist)):
        err = np.abs(dist[i:] - (dist[i] + L))
        j = i + int(np.argmin(err))
        if err[j - i] >= 0.2 * L:
            continue
        Tg = np.linalg.inv(T_of(pg[i], qg[i])) @ T_of(pg[j], qg[j])
        Te = np.linalg.inv(T_of(pe[i], qe[i])) @ T_of(pe[j], qe[j])
        Te[:3, 3] *= scale
        Err = np.linalg.inv(Tg) @ Te
        pct.append(np.linalg.norm(Err[:3, 3]) / L * 100)
        dpm.append(np.degrees(np.arccos(np.clip((np.trace(Err[:3, :3]) - 1) / 2, -1, 1))) / L)
    pct, dpm = np.array(pct), np.array(dpm)
    return len(pct), np.sqrt((pct ** 2).mean()), np.median(pct), np.sqrt((dpm ** 2).mean()), np.median(dpm)


def main():
    tg, pg_all, qg_all = load(sys.argv[1])
    te, pe_all, qe_all = load(sys.argv[2])
    # evo compares float seconds; rpg's rule on exact ns (the 4 repeated
    # estimate stamps are ~equidistant from two gt poses: float rounding
    # decides which one the second copy gets).
    for name, pairs in (('evo', associate_evo(tg * 1e-9, te * 1e-9)),
                        ('rpg float s', associate_rpg(tg * 1e-9, te * 1e-9, 0.02)),
                        ('rpg exact ns', associate_rpg(tg, te))):
        g = np.array([m[0] for m in pairs])
        e = np.array([m[1] for m in pairs])
        pg, qg, pe, qe = pg_all[g], qg_all[g], pe_all[e], qe_all[e]
        print(f'[{name} association] matched {len(pairs)}')
        for label, fit in (('se3 (svd)', umeyama_svd(pg, pe, False)), ('se3 (horn)', horn_quaternion(pg, pe)),
                           ('sim3', umeyama_svd(pg, pe, True)), ('posyaw (scan)', posyaw_scan(pg, pe)),
                           ('none', (1.0, np.eye(3), np.zeros(3)))):
            s, R, t = fit
            tr, rot = ate(pg, qg, pe, qe, s, R, t)
            print(f'  {label:14s} trans_rmse {tr:.7f} m  rot_rmse {rot:.6f} deg  scale {s:.6f}')
        total = np.linalg.norm(np.diff(pg_all, axis=0), axis=1).sum()
        for f in (0.1, 0.2, 0.3, 0.4, 0.5):
            L = np.trunc(f * total * 100) / 100
            n, prms, pmed, drms, dmed = rel_error(pg, qg, pe, qe, L)
            print(f'  RE L={L:.2f} n={n} trans% rmse {prms:.6f} median {pmed:.6f}  deg/m rmse {drms:.6f} median {dmed:.6f}')


if __name__ == '__main__':
    main()
