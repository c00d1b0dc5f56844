"""Run benchmark scripts for this checkout and for another build, back to back, in one run.

Each build runs its own copy of each script (``TREE/bench/NAME``) with its own package first
on ``sys.path``, so a change of the core is measured against the commit before it on the same
machine within minutes (the machine's speed varies ~3x from day to day). Example: the numba
build before the native extension::

    git worktree add /tmp/base 33cc494
    pip install --target /tmp/numba_site --no-deps numba==0.68.1 llvmlite==0.50.0
    python bench/bench_builds.py --base /tmp/base --base-path /tmp/numba_site bench_fk.py
"""

import argparse
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def run(tree, extra_path, script, args):
    """Return the stdout of TREE/bench/SCRIPT run with TREE (and extra_path) first on sys.path."""
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(
        [tree] + ([extra_path] if extra_path else []) + [env.get('PYTHONPATH', '')])
    p = subprocess.run([sys.executable, os.path.join(tree, 'bench', script)] + args, env=env,
                       capture_output=True, text=True, cwd=tree)
    if p.returncode != 0:
        raise RuntimeError(f'{tree}/bench/{script} failed: {p.stderr[-3000:]}')
    return p.stdout


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--base', required=True, help='source tree of the other build')
    ap.add_argument('--base-path', help='extra sys.path entry for it (e.g. its numba)')
    ap.add_argument('--args', default='', help='arguments for every script')
    ap.add_argument('scripts', nargs='+')
    args = ap.parse_args(argv)
    this = os.path.dirname(HERE)
    for script in args.scripts:
        for label, tree, extra in (('base: ' + args.base, args.base, args.base_path),
                                   ('this checkout', this, None)):
            print(f'## {script}, {label}\n')
            print(run(tree, extra, script, args.args.split()))
            sys.stdout.flush()


if __name__ == '__main__':
    main()
