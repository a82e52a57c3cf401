#!/usr/bin/python3
"""The realism table over several seeds: renders the two real V1_01 clips
(the stereo clip at rest and the mono clip in motion) with `crvios sim` for
each seed, compares each render with `crvios sim-compare`, and prints the
sim/real ratio of every statistic per seed with the median.

  scripts/realism_seeds.py --euroc ../shared/data/euroc --out DIR [--seeds 1-5]
                           [--crvios build/bin/crvios] [--jobs 2]

Why seeds: a seed draws the room's layout (where the textured patches,
strips and objects lie), and a clip seen from one place (V1_01_micro is
at rest) measures only the part of the room in view there. One seed's
table says how that layout looks, the median over seeds how the sim does.

Renders already in DIR are reused (delete DIR to re-render). Writes
DIR/realism_seeds.md (the tables) and DIR/realism_seeds.json (all numbers).
"""
import argparse
import concurrent.futures
import json
import os
import statistics
import subprocess
import sys

CLIPS = {  # name: (folder under --euroc, mono)
    'V1_01_micro': ('V1_01_micro', False),
    'V1_01_motion_mono': ('V1_01_motion_mono', True),
}
TRAJECTORY = 'groundtruth/V1_01_easy.tum'


def seeds_of(text):
    out = []
    for part in text.split(','):
        lo, _, hi = part.partition('-')
        try:
            first, last = int(lo), int(hi or lo)
        except ValueError:
            sys.exit(f'realism_seeds: --seeds {text}: expected seeds as N, N-M or a comma list of them (e.g. 1-5)')
        if first < 0 or last < first:
            sys.exit(f'realism_seeds: --seeds {text}: expected non-negative seeds, N-M with N <= M')
        out.extend(range(first, last + 1))
    return out


def run(cmd, log):
    with open(log, 'w') as f:
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        sys.exit(f'realism_seeds: {" ".join(cmd)} failed (exit {r.returncode}); see {log}')


def one(args, clip, seed):
    folder, mono = CLIPS[clip]
    real = os.path.join(args.euroc, folder)
    sim = os.path.join(args.out, f'{clip}-s{seed}', 'sim')
    cmp_dir = os.path.join(args.out, f'{clip}-s{seed}', 'compare')
    if not os.path.exists(os.path.join(sim, 'sim.json')):
        cmd = [args.crvios, 'sim', '--trajectory', os.path.join(args.euroc, TRAJECTORY), '--frames-from', real,
               '--calib', real, '--seed', str(seed), '--threads', '1', '--out', sim]
        if mono:
            cmd.append('--mono')
        os.makedirs(os.path.dirname(sim), exist_ok=True)
        run(cmd, sim + '.log')
    run([args.crvios, 'sim-compare', '--real', real, '--sim', sim, '--real-groundtruth',
         os.path.join(args.euroc, TRAJECTORY), '--out', cmp_dir], cmp_dir + '.log')
    with open(os.path.join(cmp_dir, 'report.json')) as f:
        return clip, seed, json.load(f)


def lower_half(share):
    return sum(share[len(share) // 2:]) if share else float('nan')


def upper_stereo(c):
    share, match = c.get('stereo_band_share', []), c.get('stereo_band_match', [])
    s = sum(share[:-1])
    return sum(a * b for a, b in zip(share[:-1], match[:-1])) / s if s > 0 else float('nan')


def statistics_of(c):
    """(name, value, bound) of one clip's report; bound: +-fraction for
    images, a factor for the IMU bands, None for a diagnostic."""
    rows = [('FAST corners / frame', c['fast_corners'], 0.25), ('grid cells with a corner', c['grid_coverage'], 0.25),
            ('FAST corners in lower half', lower_half(c.get('fast_band_share', [])), 0.25)]
    for h, v in zip((1, 5, 10), c['klt_survival']):
        rows.append((f'KLT survival {h} frame{"s" if h > 1 else ""}', v, 0.25))
    if 'stereo_match' in c:
        rows.append(('stereo match rate', c['stereo_match'], 0.25))
        rows.append(('stereo match, rows 0-75 % (diagnostic)', upper_stereo(c), None))
    rows += [('intensity mean', c['intensity_mean'], 0.25), ('intensity std', c['intensity_std'], 0.25),
             ('noise sigma (DN)', c['noise_sigma'], 0.25), ('Laplacian variance', c['laplacian_var'], 0.25),
             ('gradient energy', c['gradient_energy'], 0.25)]
    if 'imu' in c:
        for kind in ('gyro', 'accel'):
            for (lo, hi), v in zip(c['imu']['bands_hz'], c['imu'][kind]):
                rows.append((f'{kind} {lo:g}-{hi:g} Hz', v, 1.5))
    return rows


def within(ratio, bound):
    if bound is None:
        return ''
    ok = (1 / bound <= ratio <= bound) if bound > 1 else abs(ratio - 1) <= bound
    return 'ok' if ok else '**out**'


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--euroc', required=True, help='the folder holding V1_01_micro, V1_01_motion_mono, groundtruth/')
    ap.add_argument('--out', required=True)
    ap.add_argument('--seeds', default='1-5')
    ap.add_argument('--crvios', default=os.path.join(os.path.dirname(__file__), '..', 'build', 'bin', 'crvios'))
    ap.add_argument('--jobs', type=int, default=2)
    args = ap.parse_args()
    for clip, (folder, _) in CLIPS.items():
        if not os.path.isdir(os.path.join(args.euroc, folder)):
            sys.exit(f'realism_seeds: {os.path.join(args.euroc, folder)}: not a folder (--euroc)')
    seeds = seeds_of(args.seeds)
    if not os.access(args.crvios, os.X_OK):
        sys.exit(f'realism_seeds: {args.crvios}: no crvios executable there (build first, or --crvios)')
    os.makedirs(args.out, exist_ok=True)
    reports = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for clip, seed, rep in pool.map(lambda cs: one(args, *cs), [(c, s) for c in CLIPS for s in seeds]):
            reports.setdefault(clip, {})[seed] = rep
    lines, dump = [], {}
    for clip in CLIPS:
        per_seed = {s: statistics_of(reports[clip][s]['sim']) for s in seeds}
        real = statistics_of(reports[clip][seeds[0]]['real'])
        lines += [f'### {clip}: sim / real, seeds {args.seeds}', '',
                  '| statistic | real | ' + ' | '.join(f'seed {s}' for s in seeds) + ' | median | |',
                  '|---|---|' + '---|' * len(seeds) + '---|---|']
        dump[clip] = {}
        for k, (name, value, bound) in enumerate(real):
            ratios = [per_seed[s][k][1] / value if value else float('nan') for s in seeds]
            med = statistics.median(ratios)
            dump[clip][name] = {'real': value, 'ratios': dict(zip(seeds, ratios)), 'median': med}
            lines.append(f'| {name} | {value:.4g} | ' + ' | '.join(f'{r:.2f}' for r in ratios) +
                         f' | **{med:.2f}** | {within(med, bound)} |')
        lines.append('')
    text = '\n'.join(lines)
    print(text)
    with open(os.path.join(args.out, 'realism_seeds.md'), 'w') as f:
        f.write(text + '\n')
    with open(os.path.join(args.out, 'realism_seeds.json'), 'w') as f:
        json.dump(dump, f, indent=1)


if __name__ == '__main__':
    main()
