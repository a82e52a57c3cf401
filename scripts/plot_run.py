#!/usr/bin/python3
"""The figures of one crvios run folder, behind `crvios plot RUN_DIR`:
trajectory.png (top view against ground truth), errors.png (translation and
rotation error over time) and adaptation.png (scripts/plot_adaptation.py).

`crvios plot` computes the alignment with the host's evaluation (posyaw, as
`crvios eval` and summary.json) and passes its outputs here, so the figures
show exactly what the evaluation measured:

  plot_run.py --run RUN_DIR --out DIR [--gt GT --aligned ALIGNED.tum
              --errors ERRORS.csv --ate ATE.json]

Without --gt only the estimate is drawn (no errors.png).
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import matplotlib  # noqa: E402

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

from plot_adaptation import plot_adaptation  # noqa: E402
from plot_trajectory import draw_error, draw_top_view, load_errors, load_positions  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--run', required=True, help='the run folder')
    ap.add_argument('--out', required=True, help='folder for the PNGs')
    ap.add_argument('--gt', help='ground truth (EuRoC csv or TUM)')
    ap.add_argument('--aligned', help='the aligned estimate (TUM), with --gt')
    ap.add_argument('--errors', help='per-pose errors t_s,trans_err_m,rot_err_deg, with --gt')
    ap.add_argument('--ate', help='the ATE as JSON (crvios eval --json "ate"), with --gt')
    args = ap.parse_args()
    with_gt = args.gt is not None
    if with_gt and not (args.aligned and args.errors and args.ate):
        sys.exit('plot_run: --gt needs --aligned, --errors and --ate')
    name = os.path.basename(os.path.normpath(args.run))

    if with_gt:
        t_gt, p_gt = load_positions(args.gt)
        _, p_es = load_positions(args.aligned)
        with open(args.ate) as f:
            ate = json.load(f)
        headline = '%s: ATE (%s, %d poses) %.4f m, %.3f deg' % (
            name, ate['alignment'], ate['matched'], ate['trans_rmse_m'], ate['rot_rmse_deg'])
        label = 'estimate (aligned, %s)' % ate['alignment']
    else:
        p_gt = None
        _, p_es = load_positions(os.path.join(args.run, 'trajectory.tum'))
        headline = '%s: no ground truth, estimate as written' % name
        label = 'estimate'

    fig = plt.figure(figsize=(8, 7))
    draw_top_view(fig.add_subplot(1, 1, 1), p_gt, p_es, label)
    fig.suptitle(headline, fontsize=10)
    fig.tight_layout()
    written = [os.path.join(args.out, 'trajectory.png')]
    fig.savefig(written[-1], dpi=100)
    plt.close(fig)

    if with_gt:
        t_err, e_trans, e_rot = load_errors(args.errors)
        t0 = t_gt[0]
        fig = plt.figure(figsize=(10, 7))
        draw_error(fig.add_subplot(2, 1, 1), t_err - t0, e_trans, ate['trans_rmse_m'], 'b', 'translation', 'm')
        draw_error(fig.add_subplot(2, 1, 2), t_err - t0, e_rot, ate['rot_rmse_deg'], 'g', 'rotation', 'deg')
        fig.suptitle(headline, fontsize=10)
        fig.tight_layout()
        written.append(os.path.join(args.out, 'errors.png'))
        fig.savefig(written[-1], dpi=100)
        plt.close(fig)

    written.append(os.path.join(args.out, 'adaptation.png'))
    plot_adaptation(args.run, written[-1])


if __name__ == '__main__':
    main()
