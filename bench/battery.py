"""A before/after battery: every closed form's single and batch IK, FK, the stream, the tables.

Run it for two builds and compare, to show that a refactor changed no result bit::

    git worktree add /tmp/base main && (cd /tmp/base && python setup.py build_ext --inplace)
    PYTHONPATH=/tmp/base python bench/battery.py --save /tmp/before.npz
    python bench/battery.py --save /tmp/after.npz
    python bench/battery.py --compare /tmp/before.npz /tmp/after.npz
    python bench/battery.py --compare /tmp/before.npz /tmp/after.npz --within 1e-9

The last: the contract between two implementations, not bits (solution sets in any order).

The package is the one first on ``sys.path``; the arms are the shipped robots, the arms of
that tree's ``test/test_ik_geometric.py`` (one or more per family), example-robot-data's URDF
chains and trees. Targets per arm: FK of random configurations, singular (q_5 = 0, a
straight elbow) and near-singular (1e-7 off) ones, unreachable (the target's position moved
past the reach) and over-limit ones (an arm copy with halved limits). Only public entry
points are called, so the battery itself is the same for both builds. Saved: every array and
status, bit for bit (compared as bytes, NaN included).
"""

import argparse
import dataclasses
import glob
import importlib.util
import os
import sys

import numpy as np


def _arms():
    """Return [(label, robot)]: shipped configs, the families' test arms, URDF chains."""
    import dh_kinematics
    from dh_kinematics.robot_yaml import load_robot
    root = os.path.dirname(os.path.dirname(os.path.abspath(dh_kinematics.__file__)))
    out = [(os.path.basename(p), load_robot(p))
           for p in sorted(glob.glob(os.path.join(root, 'config', '*.yaml')))
           if not p.endswith('params.yaml')]
    spec = importlib.util.spec_from_file_location(
        'battery_arms', os.path.join(root, 'test', 'test_ik_geometric.py'))
    mod = importlib.util.module_from_spec(spec)
    sys.path.insert(0, os.path.join(root, 'test'))
    spec.loader.exec_module(mod)
    makers = {m.__name__: m for m, _ in mod.ARMS}
    for name in ('kr5_modified', 'ur3_modified', 'base_wrist_4_5', 'base_wrist_5_6',
                 'shoulder_arm', 'kr5_skewed', 'stanford_rtb', 'cobra600'):
        makers.setdefault(name, getattr(mod, name))
    out += [(name, make()) for name, make in sorted(makers.items())]
    return out


def _halved(robot):
    """Return a copy of robot with each joint's limits halved about their middle."""
    joints = []
    for j in robot.joints:
        mid, half = 0.5 * (j.lower + j.upper), 0.25 * (j.upper - j.lower)
        joints.append(dataclasses.replace(j, lower=mid - half, upper=mid + half))
    return dataclasses.replace(robot, name=robot.name + '_halved', joints=tuple(joints))


def _configurations(robot, rng):
    """Return (N, n) joint vectors: random, singular and near-singular ones."""
    lo, hi = np.maximum(robot.lower, -3.0), np.minimum(robot.upper, 3.0)
    Q = [rng.uniform(lo, hi) for _ in range(24)]
    for eps in (0.0, 1e-12, 1e-7, 1e-4):
        for k in range(robot.n):
            q = rng.uniform(lo, hi)
            q[k] = eps                         # q_5 = 0 is the wrist's, q_3 the elbow's
            Q.append(q)
    Q.append(np.zeros(robot.n))
    return np.clip(np.array(Q), robot.lower, robot.upper)


def _targets(robot, Q):
    from dh_kinematics.kinematics import end_pose
    T = end_pose(robot, Q)
    far = T[:4].copy()
    far[:, :3, 3] *= 10.0 * max(1.0, robot.reach) / np.maximum(
        np.linalg.norm(far[:, :3, 3], axis=1, keepdims=True), 1e-3)
    return np.concatenate([T, far])


def _single(out, label, robot, T, Q):
    from dh_kinematics.ik import solve_closed_form, solve_ik, Prefer
    from dh_kinematics.ik.result import IKStatus  # noqa: F401  (the status names)
    numeric = solve_closed_form(robot, T[0]) is None and robot.n > 2
    for k in range(len(T)):
        seed = Q[min(k, len(Q) - 1)] + 0.05
        for prefer in Prefer:
            if numeric and (prefer is not Prefer.CLOSEST_TO_SEED or k % 6):
                continue
            res = solve_ik(robot, T[k], seed=seed, timeout=5.0, prefer=prefer,
                           rng=np.random.default_rng(k))
            if res.solver.startswith('numeric') and (prefer is not Prefer.CLOSEST_TO_SEED or
                                                     not res.success):
                continue                   # a search bounded by its deadline: not repeatable
            key = f'{label}/single/{k}/{prefer.name}'
            out[key + '/q'] = np.asarray(res.q)
            out[key + '/status'] = np.array(str(res.status))
            out[key + '/errors'] = np.array([res.position_error, res.orientation_error])
            out[key + '/solver'] = np.array(res.solver)
            sols = getattr(res, 'solution_array', None)
            if sols is not None and len(sols):
                out[key + '/solutions'] = np.asarray(sols)
                out[key + '/within'] = np.asarray(res.within_limits)


def _batch(out, label, robot, T, Q):
    from dh_kinematics.ik import solve_ik_batch
    for path in (False, True):
        r = solve_ik_batch(robot, T, seeds=Q[0] + 0.05 if path else
                           np.concatenate([Q, Q[:4]]) + 0.05, path=path, restarts=3)
        key = f'{label}/batch/{path}'
        out[key + '/q'] = r.q
        out[key + '/success'] = r.success
        out[key + '/errors'] = np.stack([r.position_error, r.orientation_error])


def _fk(out, label, robot, Q):
    from dh_kinematics.kinematics import forward_kinematics, jacobian
    out[f'{label}/fk'] = forward_kinematics(robot, Q)
    out[f'{label}/jacobian'] = jacobian(robot, Q)
    out[f'{label}/pack'] = robot.kernel_pack
    from dh_kinematics.outputs import output_layout, output_values_batch
    tf, poses = output_values_batch(output_layout(robot, prefix='p/'), Q)
    out[f'{label}/stream/tf'], out[f'{label}/stream/poses'] = tf, poses


def _tables(out, label, robot):
    from dh_kinematics.ik import structure
    out[f'{label}/structure'] = np.array(str(structure(robot)))
    try:
        from dh_kinematics.ik.route import plan_of
        plan = plan_of(robot)
        pack = None if plan is None or plan.free_index >= 0 else plan.form.packed
    except ImportError:
        from dh_kinematics.ik.analytic import closed_form_pack
        pack = closed_form_pack(robot) if structure(robot) else None
    if pack is not None:
        out[f'{label}/closed_form_pack'] = pack


def _free_joint(out, label, robot, T, Q):
    from dh_kinematics.ik import solve_ik
    for k in range(0, len(T), 5):
        for v in (None, 0.3, -1.1):
            try:
                res = solve_ik(robot, T[k], seed=Q[min(k, len(Q) - 1)] + 0.05, free_value=v,
                               timeout=5.0, rng=np.random.default_rng(k))
            except ValueError as exc:
                out[f'{label}/free/{k}/{v}/error'] = np.array(str(exc))
                continue
            out[f'{label}/free/{k}/{v}/q'] = np.asarray(res.q)
            out[f'{label}/free/{k}/{v}/status'] = np.array(str(res.status))


def _general_6r(out):
    """Every solution of general 6R arms (test_ik_general_6r's random arms)."""
    import dh_kinematics
    from dh_kinematics.ik import solve_ik_general_6r
    from dh_kinematics.kinematics import end_pose
    root = os.path.dirname(os.path.dirname(os.path.abspath(dh_kinematics.__file__)))
    spec = importlib.util.spec_from_file_location(
        'battery_6r', os.path.join(root, 'test', 'test_ik_general_6r.py'))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rng = np.random.default_rng(6)
    for a in range(4):
        arm = mod.random_arm(rng, modified=a % 2 == 1, tool=a >= 2)
        if a == 3:                             # solutions outside the limits too
            arm = dataclasses.replace(arm, joints=tuple(
                dataclasses.replace(j, lower=-1.0, upper=1.0) for j in arm.joints))
        for k in range(3):
            q = rng.uniform(-1.0, 1.0, 6)
            res = solve_ik_general_6r(arm, end_pose(arm, q), seed=q + 0.05)
            out[f'general_6r/{a}/{k}/solutions'] = np.asarray(res.solution_array)
            out[f'general_6r/{a}/{k}/q'] = np.asarray(res.q)
            out[f'general_6r/{a}/{k}/within'] = np.asarray(res.within_limits)


def _urdfs(out):
    """Example-robot-data's URDFs: the imported chains' tables and the trees' stream values."""
    from importlib.metadata import distribution
    from dh_kinematics.description import description_from_urdf
    from dh_kinematics.outputs import output_layout, output_values_batch
    root = str(distribution('example-robot-data').locate_file(
        'cmeel.prefix/share/example-robot-data/robots'))
    rng = np.random.default_rng(7)
    for path in sorted(glob.glob(os.path.join(root, '*', 'urdf', '*.urdf')))[:40]:
        label = 'urdf/' + os.path.basename(path)
        try:
            with open(path) as f:
                d = description_from_urdf(f.read(), source=path)
        except Exception as exc:                      # noqa: BLE001  (recorded as it is)
            out[label + '/error'] = np.array(type(exc).__name__)
            continue
        if d.robot is not None:
            out[label + '/pack'] = d.robot.kernel_pack
        layout = output_layout(d.robot, urdf=d.frames, tree=d.tree)
        v = layout.n_values
        if v:
            Q = rng.uniform(np.maximum(d.tree.lower, -3.0), np.minimum(d.tree.upper, 3.0),
                            (8, v))
            tf, poses = output_values_batch(layout, Q)
            out[label + '/tf'] = tf
            out[label + '/poses'] = poses


def run():
    """Return the battery's results: {key: array}."""
    rng = np.random.default_rng(2026)
    out = {}
    arms = _arms()
    for label, robot in arms + [(label + '_halved', _halved(r)) for label, r in arms]:
        Q = _configurations(robot, rng)
        T = _targets(robot, Q)
        _fk(out, label, robot, Q)
        _tables(out, label, robot)
        _single(out, label, robot, T, Q)
        _batch(out, label, robot, T, Q)
        if robot.n == 7:
            _free_joint(out, label, robot, T, Q)
    _urdfs(out)
    _general_6r(out)
    return out


def compare(a, b):
    """Print the keys whose arrays differ (as bytes) or that only one file has; return count."""
    A, B = np.load(a), np.load(b)
    bad = 0
    for key in sorted(set(A.files) | set(B.files)):
        if key not in A.files or key not in B.files:
            print(f'only in {"after" if key in B.files else "before"}: {key}')
            bad += 1
            continue
        x, y = A[key], B[key]
        if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
            print(f'differs: {key}')
            bad += 1
    print(f'{len(set(A.files) | set(B.files))} arrays, {bad} differ')
    return bad


def _angle_gap(x, y):
    """Return |x - y| with differences of whole turns removed, elementwise."""
    d = np.asarray(x, float) - np.asarray(y, float)
    return np.abs(d - 2 * np.pi * np.round(d / (2 * np.pi)))


def _same_rows(x, y, tol):
    """Whether every row of x has one of y within tol (modulo 2 pi) and back, one to one."""
    if x.shape != y.shape:
        return False
    free = list(range(len(y)))
    for row in x:
        hit = [j for j in free if np.all(_angle_gap(row, y[j]) <= tol)]
        if not hit:
            return False
        free.remove(hit[0])
    return True


def _within(key, x, y, tol):
    """Whether arrays x (before) and y (after) of key agree as the contract between builds.

    Solution sets: the same rows modulo 2 pi within tol, in any order; answers (q): within
    tol modulo 2 pi; pose errors: each within 1e-12 where before's was, else no worse than
    10x before's; limit flags of a set: as many; the pack a kernel reads is not compared (an
    implementation's own); everything else exactly.
    """
    if key.endswith('/closed_form_pack'):
        return True                    # the table a kernel reads: the implementation's own
    if key.endswith('/solutions'):
        return _same_rows(x, y, tol)
    if key.endswith('/within') and '/single/' in key or key.startswith('general_6r/') and \
            key.endswith('/within'):
        return x.shape == y.shape and int(np.sum(x)) == int(np.sum(y))
    if key.endswith('/q'):
        return x.shape == y.shape and bool(np.all(_angle_gap(x, y) <= tol))
    if key.endswith('/errors'):
        bound = np.maximum(1e-12, 10.0 * x)
        return x.shape == y.shape and bool(np.all((y <= bound) | (np.isinf(x) & np.isinf(y))))
    return x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()


def _renamed(x, names):
    """Return string array x with the family names renamed (``analytic:OLD`` too)."""
    if x.dtype.kind != 'U' or x.shape != ():
        return x
    text = str(x)
    for old, new in names.items():
        if text == old or text.startswith('analytic:' + old) and text[9 + len(old):] in (
                '', '+polish'):
            text = text.replace(old, new, 1)
    return np.array(text)


def _cases():
    """Return {label: (robot, targets)} as :func:`run` builds them (its rng, its order)."""
    rng = np.random.default_rng(2026)
    arms = _arms()
    out = {}
    for label, robot in arms + [(label + '_halved', _halved(r)) for label, r in arms]:
        out[label] = (robot, _targets(robot, _configurations(robot, rng)))
    return out


def _worst(robot, T, rows):
    """Return the largest (position, orientation) error of the rows' FK against T."""
    from dh_kinematics.ik.pose_error import pose_error
    from dh_kinematics.kinematics import end_pose
    _, ep, eo = pose_error(end_pose(robot, np.atleast_2d(rows)), T)
    return float(np.max(ep)), float(np.max(eo))


def _reaches(robot, T, rows, tol=1e-12):
    """Whether every row reaches T: position within tol, orientation within 10 tol."""
    ep, eo = _worst(robot, T, rows)
    return ep <= tol and eo <= 10 * tol


def _no_worse(robot, T, before, after):
    """Whether after's rows reach T to 1e-12 (1e-11 rad), or at least as well as before's."""
    pb, ob = _worst(robot, T, before)
    pa, oa = _worst(robot, T, after)
    return pa <= max(1e-12, 2 * pb) and oa <= max(1e-11, 2 * ob)


#: The first target index of _configurations' singular and near-singular configurations.
_SINGULAR_FROM = 24


def _tied(robot, prefer, x, y):
    """Whether answers x and y score the same under prefer (within 1e-9 relative)."""
    if prefer == 'MANIPULABILITY':
        from dh_kinematics.kinematics import manipulability
        a, b = manipulability(robot, x), manipulability(robot, y)
    else:
        from dh_kinematics.kernels.ik import solution_score
        a, b = (solution_score(q, q, robot.lower, robot.upper, True) for q in (x, y))
    return abs(a - b) <= 1e-9 * max(1.0, abs(a))


def _at_limit(robot, rows, tol=1e-12):
    """Whether each row has a joint on one of its limits (within tol)."""
    rows = np.atleast_2d(rows)
    return bool(np.all(np.any((np.abs(rows - robot.lower) <= tol) |
                              (np.abs(rows - robot.upper) <= tol), axis=1)))


def _limit_flip(key, A, B, cases):
    """Whether key's case differs only by solutions on a joint limit now counted within it.

    Before, a solution at a joint's end stop was within its limits or not by the rounding of
    its kernel; now one within AT_LIMIT (1e-13) is put on the limit and counted within
    (``native/ik/numeric.hpp`` shift_lane). Single: after's limit flags are before's but for
    rows that turned True, each with a joint on a limit, every row reaching the pose; the
    case's status, answer and errors follow from them. Batch: the targets whose success
    turned True, or whose answer moved, answer with a joint on a limit, reaching the pose.
    """
    parts = key.split('/')
    label = parts[0]
    if label not in cases or len(parts) < 4:
        return False
    robot, targets = cases[label]
    base = '/'.join(parts[:-1]) + '/'
    if parts[1] == 'batch':
        if base + 'success' not in A.files or base + 'success' not in B.files:
            return False
        sa, sb, qa, qb = A[base + 'success'], B[base + 'success'], A[base + 'q'], B[base + 'q']
        moved = np.flatnonzero((sa != sb) | np.any(_angle_gap(qa, qb) > 1e-9, axis=1) & sb)
        return bool(len(moved)) and not np.any(sa & ~sb) and all(
            _at_limit(robot, qb[k]) and _reaches(robot, targets[k], qb[k]) for k in moved)
    if parts[1] != 'single' or base + 'within' not in B.files:
        return False
    wb, sols = B[base + 'within'], B[base + 'solutions']
    if base + 'within' in A.files:            # before's flag of the row nearest each of after's
        wa_rows, sa = A[base + 'within'], A[base + 'solutions']
        near = [np.argmin(_angle_gap(r, sa).max(axis=1)) for r in sols]
        wa = np.array([bool(wa_rows[j]) and _angle_gap(r, sa[j]).max() <= 1e-6
                       for j, r in zip(near, sols)])
        if np.sum(wa_rows) > np.sum(wb):
            return False
    else:
        wa = np.zeros_like(wb)
    if not np.any(wb & ~wa):
        return False
    T = targets[int(parts[2])]
    return _at_limit(robot, sols[wb & ~wa]) and _reaches(robot, T, sols)


def _solved(A, B, base):
    """Return the batch's targets (of key prefix base) either build solves, or None.

    A target the batch solves in neither has no answer to compare (its q is the search's
    best residual).
    """
    key = base + 'success'
    return A[key] | B[key] if key in A.files and key in B.files else None


def _conditioned(key, x, y, cases, A, B):
    """Return why x and y (before, after) may differ as they do, or None if they may not.

    'tie': an answer of MANIPULABILITY or FARTHEST_FROM_LIMITS that is another solution with
    the same score (an elbow's mirror images tie; symmetric limits), both reaching the pose.
    'singular': a singular or near-singular target (a wrist at q_5 ~ 0, an elbow at its
    fold), where a solution is fixed only to about the square root of round-off, or not at
    all (the wrist's q_4 and q_6 at q_5 = 1e-12, a continuum): after's rows reach the pose
    to 1e-12 (1e-11 rad) or no worse than before's (a planar arm's straight elbow fixes q_1 +
    q_2 only to 2e-8 rad in both), and after has as many solutions, or each arm branch (the
    first three joints, or the last three of a family read from the end) of one set is within
    1e-6 rad of one of the other's.
    """
    parts = key.split('/')
    label = parts[0]
    if label not in cases or len(parts) < 4 or parts[1] not in ('single', 'batch'):
        return None
    robot, targets = cases[label]
    singular_k = range(_SINGULAR_FROM, len(targets) - 4)          # the last 4: out of reach
    if parts[1] == 'batch':
        solved = _solved(A, B, '/'.join(parts[:-1]) + '/')
        if key.endswith('/errors') and x.shape == y.shape and solved is not None:
            return 'unsolved' if _within(key, x[:, solved], y[:, solved], 0.0) else None
        if not key.endswith('/q') or x.shape != y.shape:
            return None
        succeeded = np.ones(len(x), bool) if solved is None else solved
        rows = np.flatnonzero(np.any(_angle_gap(x, y) > 1e-9, axis=1) & succeeded)
        ok = all(k in singular_k and _no_worse(robot, targets[k], x[k], y[k]) for k in rows)
        return 'singular' if ok else None
    k = int(parts[2])
    T = targets[k]
    if key.endswith('/q') and parts[3] in ('MANIPULABILITY', 'FARTHEST_FROM_LIMITS'):
        if _reaches(robot, T, [x, y]) and _tied(robot, parts[3], x, y):
            return 'tie'
    if k not in singular_k:
        return None
    if key.endswith('/solutions'):
        # each arm branch (the first three joints; the last three of a family read from the
        # end, whose wrist is joints 1-3) of before's set in after's, and back
        from dh_kinematics.ik import structure
        arm = slice(-3, None) if str(structure(robot)).startswith('base_wrist') else slice(3)
        near = (lambda X, Y: all(np.any(np.all(_angle_gap(r[arm], Y[:, arm]) <= 1e-6, axis=1))
                                 for r in X))
        same = len(y) >= len(x) or near(x, y) and near(y, x)
        return 'singular' if same and _no_worse(robot, T, x, y) else None
    if key.endswith('/q'):
        return 'singular' if _no_worse(robot, T, x, y) else None
    return None


def compare_within(a, b, tol=1e-9, names=None):
    """Print the keys whose arrays differ beyond the contract (:func:`_within`); return count.

    ``names``: {old: new} family names (a family merged into another). Keys that differ only
    as a singular target's may (:func:`_conditioned`) are counted apart, with the limit flags
    of their solution sets (:func:`_conditioned`'s reasons).
    """
    A, B = np.load(a), np.load(b)
    bad, apart, cases = 0, [], None
    for key in sorted(set(A.files) | set(B.files)):
        if key not in A.files or key not in B.files:
            if cases is None:
                cases = _cases()
            if key not in A.files and _limit_flip(key, A, B, cases):
                apart.append(('limit', key))     # a case before left out (failed), now solved
                continue
            print(f'only in {"after" if key in B.files else "before"}: {key}')
            bad += 1
            continue
        x, y = _renamed(A[key], names or {}), B[key]
        if _within(key, x, y, tol):
            continue
        if cases is None:
            cases = _cases()
        why = _conditioned(key, x, y, cases, A, B)
        if not why and _limit_flip(key, A, B, cases):
            why = 'limit'
        if why:
            apart.append((why, key))
            continue
        if key.endswith('/within') and ('singular', key[:-len('within')] + 'solutions') in apart:
            continue
        print(f'differs: {key}')
        bad += 1
    for why, key in apart:
        print(f'{why}: {key}')
    counts = {w: sum(1 for v, _ in apart if v == w)
              for w in ('tie', 'singular', 'limit', 'unsolved')}
    print(f'{len(set(A.files) | set(B.files))} arrays, {bad} differ beyond the contract '
          f'(solutions and answers within {tol:g} rad modulo 2 pi); apart: {counts["tie"]} '
          f'answers tied in their score, {counts["singular"]} at singular targets (reaching the '
          f'pose as well, no solution lost), {counts["limit"]} with solutions on a joint '
          f'limit now within it, {counts["unsolved"]} batch errors of targets neither solves')
    return bad


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--save', help='write the results to this .npz')
    ap.add_argument('--compare', nargs=2, metavar=('BEFORE', 'AFTER'))
    ap.add_argument('--within', type=float, metavar='TOL',
                    help='with --compare: the contract between two implementations instead '
                    'of bits (solution sets and answers within TOL rad modulo 2 pi, pose '
                    'errors within 1e-12, the same statuses)')
    ap.add_argument('--renamed', nargs='*', default=[], metavar='OLD=NEW',
                    help='with --within: families merged into another (solver and structure '
                    'names)')
    args = ap.parse_args(argv)
    if args.compare:
        names = dict(n.split('=', 1) for n in args.renamed)
        bad = (compare_within(*args.compare, args.within, names) if args.within is not None
               else compare(*args.compare))
        sys.exit(1 if bad else 0)
    out = run()
    np.savez(args.save, **out)
    print(f'{len(out)} arrays written to {args.save}')


if __name__ == '__main__':
    main()
