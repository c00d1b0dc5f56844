"""Measurements for calibration: a CSV with a header row, checked before anything is fitted.

Columns: one per joint, named as the nominal robot's joints (rad, or m for a prismatic
joint), then ``x, y, z`` (the marker's position in the device frame, m) and optionally
``qx, qy, qz, qw`` (its orientation: pose mode; x, y, z, w as REP 103). Other columns are
refused (a misspelt joint would otherwise go unnoticed).
"""

import csv
from dataclasses import dataclass
from typing import List, Optional

import numpy as np

from ..transforms.quaternions import matrix_from_quaternion

#: A quaternion's norm may differ from 1 by this much (a rounding of its written digits).
UNIT_TOL = 1e-6


@dataclass(frozen=True)
class Measurements:
    """Joint values Q (N, n), positions Y (N, 3), orientations R (N, 3, 3) or None."""

    Q: np.ndarray
    Y: np.ndarray
    R: Optional[np.ndarray]
    warnings: List[str]


def read_measurements(path, robot) -> Measurements:
    """Return the :class:`Measurements` of a CSV file for ``robot``.

    ValueError names the column, row and value that are wrong.
    """
    try:
        with open(path, newline='') as f:
            rows = list(csv.reader(f))
    except OSError as exc:
        raise ValueError(f'{path}: cannot read ({exc.strerror})') from None
    if not rows:
        raise ValueError(f'{path}: empty (expected a header row)')
    header = [h.strip() for h in rows[0]]
    joints = list(robot.joint_names)
    pose = 'qw' in header or 'qx' in header
    want = joints + ['x', 'y', 'z'] + (['qx', 'qy', 'qz', 'qw'] if pose else [])
    missing = [c for c in want if c not in header]
    unknown = [c for c in header if c not in want]
    if missing or unknown or len(set(header)) != len(header):
        raise ValueError(f'{path}: header {header}: ' + '; '.join(
            ([f'missing {missing}'] if missing else []) +
            ([f'unknown {unknown} (the joints are {joints})'] if unknown else []) +
            (['a column twice'] if len(set(header)) != len(header) else [])))
    col = {c: header.index(c) for c in want}
    data = []
    for k, row in enumerate(rows[1:], start=2):
        if not any(v.strip() for v in row):
            continue
        if len(row) != len(header):
            raise ValueError(f'{path}: line {k}: {len(row)} values, the header has '
                             f'{len(header)}')
        values = []
        for c in want:
            text = row[col[c]].strip()
            try:
                v = float(text)
            except ValueError:
                raise ValueError(f'{path}: line {k}, column {c}: {text!r} is not a number') \
                    from None
            if not np.isfinite(v):
                raise ValueError(f'{path}: line {k}, column {c}: {text!r} is not finite')
            values.append(v)
        data.append(values)
    if not data:
        raise ValueError(f'{path}: no measurements below the header')
    A = np.array(data)
    n = len(joints)
    Q, Y = A[:, :n], A[:, n:n + 3]
    R = None
    if pose:
        quat = A[:, n + 3:n + 7]
        norm = np.linalg.norm(quat, axis=1)
        bad = np.flatnonzero(np.abs(norm - 1.0) > UNIT_TOL)
        if len(bad):
            raise ValueError(f'{path}: line {bad[0] + 2}: qx, qy, qz, qw = '
                             f'{quat[bad[0]].tolist()} is not a unit quaternion (norm '
                             f'{norm[bad[0]]:.9g})')
        R = matrix_from_quaternion(quat / norm[:, None], check=False)
    warnings = []
    outside = ~((Q >= robot.lower) & (Q <= robot.upper))
    for k, i in zip(*np.nonzero(outside)):
        warnings.append(f'{path}: line {k + 2}: {joints[i]} = {Q[k, i]:g} is outside its '
                        f'limits [{robot.lower[i]:g}, {robot.upper[i]:g}]')
    return Measurements(Q, Y, R, warnings)
