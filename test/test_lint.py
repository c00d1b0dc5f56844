"""Linters as tests, with the ROS defaults (ament_flake8 / ament_pep257 configuration)."""

import os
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
