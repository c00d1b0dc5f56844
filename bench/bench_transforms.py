"""Benchmark the transform core against pytransform3d, spatialmath-python and scipy.

Same inputs for every library, one process, single calls and a batch of 100,000. Prints
markdown tables of times and peer/ours ratios (> 1 means we are faster). Run with
``./dev bench`` (installs the peers) or ``python bench/bench_transforms.py``.
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from common import best_time, ratio_table  # noqa: E402
from dh_kinematics import transforms as tf  # noqa: E402


def _inputs(n, seed=1):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    R = tf.matrix_from_quaternion(q)
    k, t = tf.axis_angle_from_matrix(R)
    e = tf.euler_zyz_from_matrix(R)
    T = tf.transform_from_rotation_translation(R, rng.normal(size=(n, 3)))
    return dict(q=q, R=R, k=k, t=t, e=e, T=T)


def ours(single):
    """Our operations: name -> zero-argument callable, for one value or the batch."""
    x = single
    return {
        'matrix -> quaternion': lambda: tf.quaternion_from_matrix(x['R']),
        'quaternion -> matrix': lambda: tf.matrix_from_quaternion(x['q']),
        'matrix -> axis-angle': lambda: tf.axis_angle_from_matrix(x['R']),
        'axis-angle -> matrix': lambda: tf.matrix_from_axis_angle(x['k'], x['t']),
        'matrix -> Euler ZYZ': lambda: tf.euler_zyz_from_matrix(x['R']),
        'Euler ZYZ -> matrix': lambda: tf.matrix_from_euler_zyz(x['e']),
        'transform inverse': lambda: tf.invert_transform(x['T']),
    }


def pytransform3d_ops(x, batch):
    import pytransform3d.rotations as pr
    import pytransform3d.transformations as pt
    wxyz = x['q'][..., [3, 0, 1, 2]]
    aa = np.concatenate([x['k'], x['t'][..., None]], axis=-1)
    if not batch:
        return {
            'matrix -> quaternion': lambda: pr.quaternion_from_matrix(x['R']),
            'quaternion -> matrix': lambda: pr.matrix_from_quaternion(wxyz),
            'matrix -> axis-angle': lambda: pr.axis_angle_from_matrix(x['R']),
            'axis-angle -> matrix': lambda: pr.matrix_from_axis_angle(aa),
            'matrix -> Euler ZYZ': lambda: pr.euler_from_matrix(x['R'], 2, 1, 2, False),
            'Euler ZYZ -> matrix': lambda: pr.matrix_from_euler(x['e'], 2, 1, 2, False),
            'transform inverse': lambda: pt.invert_transform(x['T']),
        }
    import pytransform3d.batch_rotations as pb
    import pytransform3d.trajectories as ptr
    return {
        'matrix -> quaternion': lambda: pb.quaternions_from_matrices(x['R']),
        'quaternion -> matrix': lambda: pb.matrices_from_quaternions(wxyz),
        'matrix -> axis-angle': lambda: pb.axis_angles_from_matrices(x['R']),
        'axis-angle -> matrix': lambda: pb.matrices_from_compact_axis_angles(
            x['k'] * x['t'][:, None]),
        'matrix -> Euler ZYZ': None,
        'Euler ZYZ -> matrix': None,
        'transform inverse': lambda: ptr.invert_transforms(x['T']),
    }


def scipy_ops(x, batch):
    from scipy.spatial.transform import Rotation
    try:
        from scipy.spatial.transform import RigidTransform
        inv = (lambda: RigidTransform.from_matrix(x['T']).inv().as_matrix())
    except ImportError:
        inv = None
    rv = x['k'] * x['t'][..., None]
    return {
        'matrix -> quaternion': lambda: Rotation.from_matrix(x['R']).as_quat(),
        'quaternion -> matrix': lambda: Rotation.from_quat(x['q']).as_matrix(),
        'matrix -> axis-angle': lambda: Rotation.from_matrix(x['R']).as_rotvec(),
        'axis-angle -> matrix': lambda: Rotation.from_rotvec(rv).as_matrix(),
        'matrix -> Euler ZYZ': lambda: Rotation.from_matrix(x['R']).as_euler('ZYZ'),
        'Euler ZYZ -> matrix': lambda: Rotation.from_euler('ZYZ', x['e']).as_matrix(),
        'transform inverse': inv,
    }


def spatialmath_ops(x, batch):
    import spatialmath.base as sb
    if not batch:
        return {
            'matrix -> quaternion': lambda: sb.r2q(x['R']),
            'quaternion -> matrix': lambda: sb.q2r(x['q'][[3, 0, 1, 2]]),
            'matrix -> axis-angle': lambda: sb.tr2angvec(x['R']),
            'axis-angle -> matrix': lambda: sb.angvec2r(x['t'], x['k']),
            'matrix -> Euler ZYZ': lambda: sb.tr2eul(x['R']),
            'Euler ZYZ -> matrix': lambda: sb.eul2r(x['e']),
            'transform inverse': lambda: sb.trinv(x['T']),
        }
    # spatialmath's base functions take one value: a batch is a Python loop over them
    wxyz = x['q'][:, [3, 0, 1, 2]]
    return {
        'matrix -> quaternion': lambda: [sb.r2q(R) for R in x['R']],
        'quaternion -> matrix': lambda: [sb.q2r(q) for q in wxyz],
        'matrix -> axis-angle': lambda: [sb.tr2angvec(R) for R in x['R']],
        'axis-angle -> matrix': lambda: [sb.angvec2r(t, k) for t, k in zip(x['t'], x['k'])],
        'matrix -> Euler ZYZ': lambda: [sb.tr2eul(R) for R in x['R']],
        'Euler ZYZ -> matrix': lambda: [sb.eul2r(e) for e in x['e']],
        'transform inverse': lambda: [sb.trinv(T) for T in x['T']],
    }


PEERS = {'pytransform3d': pytransform3d_ops, 'spatialmath': spatialmath_ops, 'scipy': scipy_ops}


def run(n_batch=100_000, repeat=5):
    """Time every operation for every library; return (single rows, batch rows, peers)."""
    data = _inputs(n_batch)
    single = {k: v[0] for k, v in data.items()}
    peers = []
    ops = {}
    for name, make in PEERS.items():
        try:
            ops[name] = (make(single, False), make(data, True))
            peers.append(name)
        except ImportError as exc:
            print(f'# {name} not installed ({exc}); skipped', file=sys.stderr)
    tables = []
    for label, x, idx in (('single call', single, 0), (f'batch of {n_batch:,}', data, 1)):
        rows = {}
        for op, fn in ours(x).items():
            rows[op] = {'dh_kinematics': best_time(fn, repeat=repeat)}
            for p in peers:
                f = ops[p][idx].get(op)
                slow = idx == 1 and p == 'spatialmath'
                rows[op][p] = None if f is None else best_time(
                    f, number=1 if slow else None, repeat=1 if slow else repeat)
        tables.append(ratio_table(label, rows, peers))
    return tables


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--batch', type=int, default=100_000)
    ap.add_argument('--repeat', type=int, default=5)
    args = ap.parse_args(argv)
    for t in run(args.batch, args.repeat):
        print(t)
        print()


if __name__ == '__main__':
    main()
