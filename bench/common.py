"""Timing helpers shared by the benchmark scripts: best-of-repeats, ratio tables."""

import timeit


def best_time(fn, number=None, repeat=5, budget=0.2):
    """Return the best time of one call of ``fn`` in seconds (best of ``repeat`` runs).

    ``number`` calls make one run; if not given it is chosen so that a run takes about
    ``budget`` seconds.
    """
    fn()  # warm up (numba compilation, caches)
    if number is None:
        t = timeit.timeit(fn, number=1)
        number = max(1, int(budget / max(t, 1e-9)))
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def fmt_time(t):
    """Format seconds as ns / us / ms."""
    if t < 1e-6:
        return f'{t * 1e9:.0f} ns'
    if t < 1e-3:
        return f'{t * 1e6:.2f} us'
    return f'{t * 1e3:.2f} ms'


def ratio_table(title, rows, peers, ours='dh_kinematics'):
    """Return a markdown table: one row per operation, time of ours and peer/ours ratios.

    ``rows`` maps operation -> {library: seconds or None (not offered)}.
    """
    head = f'| {title} | {ours} | ' + ' | '.join(f'{p} (x ours)' for p in peers) + ' |'
    lines = [head, '|' + '---|' * (len(peers) + 2)]
    for op, times in rows.items():
        t0 = times[ours]
        cells = []
        for p in peers:
            t = times.get(p)
            cells.append('n/a' if t is None else f'{fmt_time(t)} ({t / t0:.1f}x)')
        lines.append(f'| {op} | {fmt_time(t0)} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)
