#!/usr/bin/python3
"""Plot an estimated trajectory against ground truth: top view, 3D view,
translation and rotation error over time, into one PNG.

The alignment and the errors come from `crvios eval` itself (--aligned-out,
--errors-out), so the plot shows exactly what the evaluation measured.

  scripts/plot_trajectory.py --gt GT.csv|GT.tum --est EST.tum --out plot.png
      [--align posyaw|se3|sim3|none] [--max-dt S] [--crvios PATH] [--title T]
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def find_crvios(explicit):
    if explicit:
        return explicit
    if os.environ.get('CRVIOS'):
        return os.environ['CRVIOS']
    here = os.path.dirname(os.path.abspath(__file__))
    for build in ('build', 'build-release'):
        candidate = os.path.join(here, '..', build, 'bin', 'crvios')
        if os.access(candidate, os.X_OK):
            return os.path.normpath(candidate)
    on_path = shutil.which('crvios')
    if on_path:
        return on_path
    sys.exit('plot_trajectory: cannot find the crvios executable; pass --crvios PATH or set CRVIOS')


def load_positions(path):
    """Times (s) and positions of an EuRoC csv (ns, commas) or TUM file."""
    t, p = [], []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith('#'):
                continue
            if ',' in line:
                v = line.split(',')
                t.append(int(v[0].strip()) * 1e-9)
            else:
                v = line.split()
                t.append(float(v[0]))
            p.append([float(x) for x in v[1:4]])
    return np.array(t), np.array(p)


def load_errors(path):
    data = np.loadtxt(path, delimiter=',', comments='#', ndmin=2)
    return data[:, 0], data[:, 1], data[:, 2]


def draw_top_view(ax, p_gt, p_es, estimate_label='estimate (aligned)'):
    """x-y of the ground truth (if any) and the estimate, start points marked."""
    if p_gt is not None:
        ax.plot(p_gt[:, 0], p_gt[:, 1], 'k-', lw=1.0, label='ground truth')
        ax.plot(p_gt[0, 0], p_gt[0, 1], 'ko', ms=5)
    ax.plot(p_es[:, 0], p_es[:, 1], 'r-', lw=1.0, label=estimate_label)
    ax.plot(p_es[0, 0], p_es[0, 1], 'ro', ms=5)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_title('top view')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='best')


def draw_error(ax, t, error, rmse, colour, quantity, unit):
    """One error over time with its RMSE as a dashed line."""
    ax.plot(t, error, colour + '-', lw=1.0)
    ax.axhline(rmse, color=colour, ls='--', lw=0.8, label='rmse %.4f %s' % (rmse, unit))
    ax.set_xlabel('time [s]')
    ax.set_ylabel('%s error [%s]' % (quantity, unit))
    ax.set_title('%s error' % quantity)
    ax.grid(True, alpha=0.3)
    ax.legend(loc='best')


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--gt', required=True)
    ap.add_argument('--est', required=True)
    ap.add_argument('--out', required=True, help='PNG file to write')
    ap.add_argument('--align', default='posyaw', choices=['posyaw', 'se3', 'sim3', 'none'])
    ap.add_argument('--max-dt', type=float, default=None)
    ap.add_argument('--crvios', default=None, help='crvios executable')
    ap.add_argument('--title', default=None)
    args = ap.parse_args()

    crvios = find_crvios(args.crvios)
    with tempfile.TemporaryDirectory() as tmp:
        aligned = os.path.join(tmp, 'aligned.tum')
        errors = os.path.join(tmp, 'errors.csv')
        cmd = [crvios, 'eval', '--gt', args.gt, '--est', args.est, '--align', args.align, '--json',
               '--aligned-out', aligned, '--errors-out', errors]
        if args.max_dt is not None:
            cmd += ['--max-dt', str(args.max_dt)]
        run = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if run.returncode != 0:
            sys.stderr.write(run.stderr)
            sys.exit(run.returncode)
        if run.stderr:
            sys.stderr.write(run.stderr)
        result = json.loads(run.stdout)
        t_gt, p_gt = load_positions(args.gt)
        t_es, p_es = load_positions(aligned)
        t_err, e_trans, e_rot = load_errors(errors)

    ate = result['ate']
    t0 = min(t_gt[0], t_es[0])
    fig = plt.figure(figsize=(14, 10))
    title = args.title or '%s vs %s' % (os.path.basename(args.est), os.path.basename(args.gt))
    scale = ' scale %.4f' % ate['scale'] if args.align == 'sim3' else ''
    fig.suptitle('%s\nATE (%s, %d poses): %.4f m, %.3f deg%s' % (
        title, ate['alignment'], ate['matched'], ate['trans_rmse_m'], ate['rot_rmse_deg'], scale))

    draw_top_view(fig.add_subplot(2, 2, 1), p_gt, p_es)

    ax3 = fig.add_subplot(2, 2, 2, projection='3d')
    ax3.plot(p_gt[:, 0], p_gt[:, 1], p_gt[:, 2], 'k-', lw=1.0, label='ground truth')
    ax3.plot(p_es[:, 0], p_es[:, 1], p_es[:, 2], 'r-', lw=1.0, label='estimate (aligned)')
    ax3.set_xlabel('x [m]')
    ax3.set_ylabel('y [m]')
    ax3.set_zlabel('z [m]')
    ax3.set_title('3D')
    both = np.vstack([p_gt, p_es])
    centre = 0.5 * (both.max(0) + both.min(0))
    half = 0.5 * (both.max(0) - both.min(0)).max()
    ax3.set_xlim(centre[0] - half, centre[0] + half)
    ax3.set_ylim(centre[1] - half, centre[1] + half)
    ax3.set_zlim(centre[2] - half, centre[2] + half)

    draw_error(fig.add_subplot(2, 2, 3), t_err - t0, e_trans, ate['trans_rmse_m'], 'b', 'translation', 'm')
    draw_error(fig.add_subplot(2, 2, 4), t_err - t0, e_rot, ate['rot_rmse_deg'], 'g', 'rotation', 'deg')

    fig.tight_layout(rect=(0, 0, 1, 0.94))
    fig.savefig(args.out, dpi=100)
    print('wrote %s' % args.out)


if __name__ == '__main__':
    main()
