"""Linters as tests, with the ROS defaults (ament_flake8 / ament_pep257 configuration)."""

import os
import re
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PATHS = ['dh_kinematics', 'test', 'bench', 'launch', 'docs', 'setup.py']


def _run(args):
    paths = [p for p in PATHS if os.path.exists(os.path.join(ROOT, p))]
    return subprocess.run([sys.executable, '-m', *args, *paths], cwd=ROOT,
                          capture_output=True, text=True)


@pytest.mark.linter
def test_flake8():
    r = _run(['flake8'])
    assert r.returncode == 0, f'flake8 found problems:\n{r.stdout}{r.stderr}'


@pytest.mark.linter
def test_pep257():
    r = _run(['pydocstyle'])
    assert r.returncode == 0, f'pydocstyle found problems:\n{r.stdout}{r.stderr}'


@pytest.mark.linter
def test_only_the_kernel_facades_import_the_extension():
    """Each area of native/bind has one facade in dh_kinematics/kernels; no other imports it.

    An area's binding may be split by algorithm: ``bind_<area>_<part>.cpp`` (``bind_ik_plan``).
    """
    areas = ('transforms', 'chain', 'stream', 'stream_loop', 'ik', 'collision')
    facades = {os.path.join('dh_kinematics', 'kernels', f'{a}.py') for a in areas}

    def area(name):                        # the longest area the file's name is, or starts
        return max((a for a in areas if name == a or name.startswith(a + '_')), key=len,
                   default=name)
    binds = {area(f[len('bind_'):-len('.cpp')])
             for f in os.listdir(os.path.join(ROOT, 'native', 'bind')) if f.startswith('bind_')}
    assert binds == {os.path.basename(f)[:-3] for f in facades}
    importers = set()
    for top, _, files in os.walk(os.path.join(ROOT, 'dh_kinematics')):
        for f in files:
            path = os.path.join(top, f)
            if f.endswith('.py'):
                with open(path) as fh:
                    text = fh.read()
                if re.search(r'^\s*(from\s+\S*_native\s+import|from\s+\.+\s+import\s+_native|'
                             r'import\s+\S*_native)', text, re.M):
                    importers.add(os.path.relpath(path, ROOT))
    assert importers == facades
