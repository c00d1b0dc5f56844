"""The native extension's binding edges: array layouts, dtypes, shapes, NaN, size, threads.

The public functions convert their input before calling the extension; these tests call both
the public API and the extension directly, which must refuse (never crash on, never misread)
whatever it is given. Expected values come from the same call on a plain C-contiguous float64
copy, or from the documented conversion rules.
"""

import os
import sys
import threading
import time

import numpy as np
import pytest

from dh_kinematics import _native, kinematics as kin
from dh_kinematics.ik import IKResult, IKStatus, solve_ik, solve_ik_batch
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.transforms import matrix_from_axis_angle, quaternion_from_matrix
from dh_kinematics.transforms.validation import ORTHONORMALITY_TOL
from helpers import random_q

CODE = {row[0]: row[1] for row in _native.FAMILIES}
THREE = CODE['three_parallel']                             # the UR arms' family
WRIST = CODE['wrist_2_3_parallel']                         # the PUMA-type arms' family


def ur_form(robot):
    """Return the kernels' form of a UR arm: three_parallel on its axes, with its plan."""
    return (THREE, robot.kernel_pack, robot.lower, robot.upper,
            _native.ik_plan(THREE, robot.kernel_pack, 6, None))


#: stream_values' tree arguments for a layout without a URDF tree
NO_TREE = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 5)), np.zeros((0, 4, 4)))


@pytest.fixture(scope='module')
def ur5e():
    return load_robot('ur5e')


def test_non_contiguous_and_read_only_arrays_give_the_same_results(ur5e):
    Q = random_q(ur5e, np.random.default_rng(0), 40)
    ref = kin.forward_kinematics(ur5e, Q)
    wide = np.zeros((40, 2 * ur5e.n))
    wide[:, ::2] = Q
    strided = wide[:, ::2]                          # every other column: not contiguous
    assert not strided.flags.c_contiguous
    np.testing.assert_array_equal(kin.forward_kinematics(ur5e, strided), ref)
    np.testing.assert_array_equal(kin.forward_kinematics(ur5e, strided[7]), ref[7])
    fortran = np.asfortranarray(Q)
    np.testing.assert_array_equal(kin.forward_kinematics(ur5e, fortran), ref)
    frozen = Q.copy()
    frozen.setflags(write=False)
    np.testing.assert_array_equal(kin.forward_kinematics(ur5e, frozen), ref)
    np.testing.assert_array_equal(kin.jacobian(ur5e, strided[3]), kin.jacobian(ur5e, Q[3]))
    # the extension itself, handed the strided view directly, copies it
    np.testing.assert_array_equal(_native.forward_kinematics(strided, ur5e.kernel_pack), ref)
    big_endian = Q.astype('>f8')
    np.testing.assert_array_equal(_native.forward_kinematics(big_endian, ur5e.kernel_pack), ref)


def test_dtypes_are_converted_safely_or_refused_with_the_argument_named(ur5e):
    q = np.array([0, 1, 0, -1, 0, 1])
    ref = kin.forward_kinematics(ur5e, q.astype(float))
    np.testing.assert_array_equal(kin.forward_kinematics(ur5e, q), ref)          # int64
    np.testing.assert_array_equal(kin.forward_kinematics(ur5e, q.tolist()), ref)  # list
    fk = _native.forward_kinematics
    np.testing.assert_array_equal(fk(q.astype(np.float32), ur5e.kernel_pack), ref)
    with pytest.raises(TypeError, match='forward_kinematics: q: .*complex'):
        fk(q.astype(complex), ur5e.kernel_pack)
    with pytest.raises((TypeError, ValueError), match='forward_kinematics: q'):
        fk(np.array(['a'] * 6), ur5e.kernel_pack)
    with pytest.raises((TypeError, ValueError), match='forward_kinematics: q'):
        fk(object(), ur5e.kernel_pack)
    with pytest.raises(TypeError, match=r'forward_kinematics\(\) takes 2 arguments \(1 given\)'):
        fk(q)
    # the public function converts as np.asarray(q, float64) does, as before
    with pytest.warns(np.exceptions.ComplexWarning):
        np.testing.assert_array_equal(kin.forward_kinematics(ur5e, q.astype(complex)), ref)
    # an int argument refuses a float array (no silent truncation of indices)
    layout_joint = np.zeros(1)
    with pytest.raises(TypeError, match='stream_values: tf_joint'):
        _native.stream_values(q.astype(float), ur5e.kernel_pack, layout_joint,
                              np.eye(4)[None], np.eye(4)[None], *NO_TREE)


def test_shapes_and_sizes_the_kernels_index_with_are_checked(ur5e):
    q = np.zeros(6)
    with pytest.raises(ValueError, match=r'forward_kinematics: packed: 53 values is not 6 n'):
        _native.forward_kinematics(q, ur5e.kernel_pack[:-1])
    with pytest.raises(ValueError, match=r'forward_kinematics: q: expected shape \(\.\.\., 6\)'):
        _native.forward_kinematics(q[:5], ur5e.kernel_pack)
    with pytest.raises(ValueError, match=r'jacobian: q: expected shape \(\.\.\., 6\)'):
        _native.jacobian(np.float64(1.0), ur5e.kernel_pack, False)
    with pytest.raises(ValueError, match=r'end_error: packed: expected 48 values .* n = 5'):
        _native.end_error(q[:5], ur5e.kernel_pack, np.eye(4))
    with pytest.raises(ValueError, match=r'end_error: T_target: expected shape \(4, 4\)'):
        _native.end_error(q, ur5e.kernel_pack, np.eye(3))
    with pytest.raises(ValueError, match=r'solution_score: hi: expected shape \(6,\)'):
        _native.solution_score(q, q, q, q[:5], False)
    with pytest.raises(ValueError, match=r'lm_batch: T: expected shape \(3, 4, 4\)'):
        _native.lm_batch(np.zeros((3, 6)), ur5e.kernel_pack, np.zeros((2, 4, 4)),
                         (ur5e.lower, ur5e.upper, np.ones(6), 1e-6, 1e-6, False, 10), 0, 0,
                         False)
    with pytest.raises(ValueError, match=r'tf_joint\[0\] = 6 is not a joint index 0\.\.5'):
        _native.stream_values(q, ur5e.kernel_pack, np.array([6]), np.eye(4)[None],
                              np.eye(4)[None], *NO_TREE)
    with pytest.raises(ValueError, match=f'candidates: family code {WRIST} solves 6 joints, '
                                         'the model has 2'):
        _native.candidates(WRIST, load_robot('spong_planar_elbow').kernel_pack, np.eye(4),
                           np.zeros(2))
    with pytest.raises(ValueError, match='matrix_from_axis_angle: k has 2 rows, theta 3'):
        _native.matrix_from_axis_angle(np.ones((2, 3)), np.ones(3))
    template = np.zeros(100, dtype=np.uint8)
    with pytest.raises(ValueError, match='patched: row 0: value row 0 at byte 50 does not fit'):
        _native.patched(template, np.array([50]), np.array([0]), np.zeros((1, 7)),
                        np.array([], dtype=np.int64), 0, 0)
    with pytest.raises(ValueError, match=r'patched: stamp_at\[0\] = 95 outside 100 bytes'):
        _native.patched(template, np.array([0]), np.array([0]), np.zeros((1, 7)),
                        np.array([95]), 0, 0)
    with pytest.raises(ValueError, match='shift_into_limits: Q: 17 joints, at most 16'):
        _native.shift_into_limits(np.zeros((2, 17)), np.zeros(17), np.zeros(17), np.ones(17),
                                  ur5e.kernel_pack)


def test_patched_writes_values_and_a_twos_complement_stamp_where_told():
    template = np.arange(120, dtype=np.uint8)
    values = np.arange(14, dtype=float).reshape(2, 7)
    out = _native.patched(template, np.array([4, 64]), np.array([1, 0]), values,
                          np.array([112]), -2, 7)
    raw = np.frombuffer(out, dtype=np.uint8)
    np.testing.assert_array_equal(np.frombuffer(out[4:60], dtype='<f8'), values[1])
    np.testing.assert_array_equal(np.frombuffer(out[64:120], dtype='<f8')[:6], values[0, :6])
    assert out[112:120] == (2 ** 32 - 2).to_bytes(4, 'little') + (7).to_bytes(4, 'little')
    np.testing.assert_array_equal(raw[:4], template[:4])
    np.testing.assert_array_equal(raw[60:64], template[60:64])


def test_nan_is_reported_by_its_flat_index_and_by_joint_name(ur5e):
    Q = np.zeros((5, 6))
    Q[3, 2] = np.nan
    Q[4, 0] = np.inf
    with pytest.raises(ValueError, match='forward_kinematics: q: flat index 20 is not finite'):
        _native.forward_kinematics(Q, ur5e.kernel_pack)
    with pytest.raises(ValueError, match='jacobian: q: flat index 20 is not finite'):
        _native.jacobian(Q, ur5e.kernel_pack, False)
    assert _native.first_bad(Q.reshape(5, 3, 2)) == 20
    with pytest.raises(ValueError, match=r"q: joint 'elbow_joint' is nan \(not finite\)"):
        kin.forward_kinematics(ur5e, Q)
    # a large transform batch (split over threads) reports the first bad element overall
    R = np.tile(np.eye(3), (50_000, 1, 1))
    R[40_000, 0, 0] = np.nan
    R[30_000] *= 2.0
    assert _native.quaternion_from_matrix(R, True, ORTHONORMALITY_TOL)[1] == 30_000


def test_batches_too_large_to_allocate_raise_memory_error(ur5e):
    huge = np.broadcast_to(np.zeros(6), (2 ** 40, 6))    # no memory behind it
    with pytest.raises(MemoryError):
        _native.forward_kinematics(huge, ur5e.kernel_pack)   # the input copy fails
    with pytest.raises((MemoryError, ValueError)):
        kin.forward_kinematics(ur5e, huge)
    assert kin.forward_kinematics(ur5e, np.zeros(6)).shape == (8, 4, 4)   # still serving


def test_a_large_batch_split_over_threads_equals_single_calls(ur5e):
    Q = random_q(ur5e, np.random.default_rng(3), 100_000)
    T = kin.forward_kinematics(ur5e, Q)
    J = kin.jacobian(ur5e, Q[:5_000])
    for k in (0, 1, 49_999, 50_000, 77_777, 99_999):
        np.testing.assert_array_equal(T[k], kin.forward_kinematics(ur5e, Q[k]))
    for k in (0, 2_500, 4_999):
        np.testing.assert_array_equal(J[k], kin.jacobian(ur5e, Q[k]))


def test_a_forked_child_runs_parallel_batches_on_its_own_threads(ur5e):
    """The parent's worker threads do not exist in a fork: the child must not wait for them."""
    Q = random_q(ur5e, np.random.default_rng(4), 5_000)
    ref = kin.forward_kinematics(ur5e, Q)             # the parent's pool is running now
    pid = os.fork()
    if pid == 0:                                      # pragma: no cover (the child)
        ok = np.array_equal(kin.forward_kinematics(ur5e, Q), ref)
        os._exit(0 if ok else 1)
    deadline = time.monotonic() + 60
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done or time.monotonic() > deadline:
            break
        time.sleep(0.01)
    if not done:
        os.kill(pid, 9)
        os.waitpid(pid, 0)
    assert done and os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0


def test_calls_from_several_threads_at_once_match_sequential_calls():
    robots = [load_robot(n) for n in ('ur5e', 'panda', 'puma560', 'stanford_arm')]
    rng = np.random.default_rng(5)
    work = []
    for r in robots:
        Q = random_q(r, rng, 30)
        work.append((r, Q, kin.end_pose(r, Q)))
    R = matrix_from_axis_angle(rng.normal(size=(20_000, 3)), rng.uniform(-3, 3, 20_000))

    def run(r, Q, T):
        out = [kin.forward_kinematics(r, Q), kin.jacobian(r, Q[0]), quaternion_from_matrix(R)]
        out += [solve_ik(r, T[k], seed=Q[(k + 1) % len(Q)], rng=np.random.default_rng(k)).q
                for k in range(10)]
        out.append(solve_ik_batch(r, T[:8], seed=1).q)
        return out

    expected = [run(*w) for w in work]
    results, errors = {}, []

    def worker(i):
        try:
            for _ in range(3):
                results.setdefault(i, []).append(run(*work[i % len(work)]))
        except Exception as exc:  # noqa: B902 -- reported below
            errors.append(exc)

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for i, runs in results.items():
        for got in runs:
            for a, b in zip(got, expected[i % len(work)]):
                np.testing.assert_array_equal(a, b)


def test_a_long_batch_releases_the_gil(ur5e):
    """Python keeps running while a batch IK call is in progress in another thread.

    Were the GIL held through the compiled call, the counting loop could not run between the
    solver's start and its end (no tick), apart from the microseconds of Python around it.
    """
    rng = np.random.default_rng(1)
    T = kin.end_pose(ur5e, random_q(ur5e, rng, 400))
    T[:, :3, 3] *= 1.5                        # mostly unreachable: every restart is tried
    started, done, ticks = threading.Event(), threading.Event(), []

    def solve():
        started.set()
        solve_ik_batch(ur5e, T, restarts=20, seed=0)
        done.set()

    t = threading.Thread(target=solve)
    t.start()
    started.wait()
    while not done.is_set():
        ticks.append(1)
    t.join()
    assert len(ticks) > 10_000


@pytest.mark.filterwarnings('error')
def test_random_arguments_to_every_entry_point_raise_or_answer_never_crash():
    """Seeded random calls of every native function: wrong counts, types, dtypes, shapes,
    NaN, inf and huge values, beside valid models and transforms. Each call returns or raises
    TypeError / ValueError / MemoryError, with no warning (a complex value is refused, not
    cast); a crash would end the test process. 200,000 such calls ran clean once.
    """
    rng = np.random.default_rng(18)
    ur5e = load_robot('ur5e')
    names = [n for n in dir(_native) if callable(getattr(_native, n)) and not n.startswith('_')]
    assert {'forward_kinematics', 'lm_batch', 'solutions', 'patched'} <= set(names)

    def value():
        pick = rng.integers(12)
        if pick == 0:
            return [None, 'x', object(), 1.5, True, -1, 3][rng.integers(7)]
        if pick == 1:
            return ur5e.kernel_pack
        if pick == 2:
            return np.eye(4)
        if pick == 3:
            return np.zeros(6)
        if pick == 4:
            return int(rng.integers(-2, 9))           # small: iteration counts stay bounded
        shape = tuple(int(s) for s in rng.integers(0, 7, size=rng.integers(0, 4)))
        dtype = [np.float64, np.float32, np.int64, np.uint8, complex, bool][rng.integers(6)]
        a = rng.normal(size=shape) * 10 ** rng.integers(0, 300)
        if a.size and rng.random() < 0.5:
            a.flat[rng.integers(a.size)] = [np.nan, np.inf, -np.inf][rng.integers(3)]
        with np.errstate(all='ignore'):
            out = a.astype(dtype) if dtype is not complex else a + 1j
        return out[::2] if out.ndim and rng.random() < 0.2 else out

    calls = 0
    for _ in range(4000):
        fn = getattr(_native, names[rng.integers(len(names))])
        args = [value() for _ in range(rng.integers(0, 14))]
        try:
            fn(*args)
        except (TypeError, ValueError, MemoryError, OverflowError):
            pass
        calls += 1
    assert calls == 4000
    # and the extension still answers correctly
    np.testing.assert_array_equal(_native.forward_kinematics(np.zeros(6), ur5e.kernel_pack),
                                  kin.forward_kinematics(ur5e, np.zeros(6)))


def test_solve_refuses_what_it_does_not_check_itself_and_otherwise_equals_solutions(ur5e):
    """``solve`` (solve_closed_form's one call) answers False for a target or seed it would
    have to convert or that fails its check, so that the caller's checks name the field; its
    answers are ``solutions``' (same rows, flags and errors of the answer) in an IKResult.
    """
    q = np.array([0.3, -1.1, 1.2, -0.4, 0.8, 0.2])
    T = kin.end_pose(ur5e, q)
    form = ur_form(ur5e)
    tolerances = (1e-6, 1e-6, False, False, ORTHONORMALITY_TOL)
    solver = 'analytic:three_parallel'

    def solve(T, seed, lo=ur5e.lower, hi=ur5e.upper):
        return _native.solve(form[:2] + (lo, hi) + form[4:], T, seed, tolerances, -1, 0.0, solver)

    bad_rotation = T.copy()
    bad_rotation[0, 0] += 1e-3
    Sub = type('Sub', (np.ndarray,), {})
    nan_seed = q.copy()
    nan_seed[2] = np.nan
    for target, seed in [(T.tolist(), q), (T.astype(np.float32), q), (T.T, q), (T[:3], q),
                         (bad_rotation, q), (T, q.tolist()), (T, nan_seed), (T, q[:5]),
                         (T, q.astype(np.float32)), (T.view(Sub), q), (T, q.view(Sub))]:
        assert solve(target, seed) is False
    res = solve(T, q + 0.05)
    Qs, eps, eos, inside = _native.solutions(form, T, q + 0.05, tolerances)
    assert type(res) is IKResult and res.status is IKStatus.SUCCESS and res.solver == solver
    np.testing.assert_array_equal(res.solution_array, Qs)
    i = res.within_limits.index(True)
    assert res.within_limits == inside.tolist() and res.message == 'solved'
    assert (res.position_error, res.orientation_error) == (eps[i], eos[i]) < (1e-12, 1)
    np.testing.assert_array_equal(res.q, Qs[i])
    assert np.abs(res.q - q).max() < 1e-9                     # the seed's neighbour first
    res.q[0] = 9.0                                            # q is its own array
    assert res.solution_array[i, 0] != 9.0
    narrow = solve(T, q, ur5e.lower / 100, ur5e.upper / 100)   # solutions, none in limits
    assert narrow.status is IKStatus.JOINT_LIMITS and not any(narrow.within_limits)
    assert narrow.message == f'{len(narrow.solutions)} solution(s), none within the joint limits'
    np.testing.assert_array_equal(narrow.q, narrow.solutions[0])
    far = T.copy()
    far[:3, 3] = [5.0, 0.0, 0.0]                                # out of reach: no solution
    assert solve(far, q) is None
    with pytest.raises(ValueError, match='solve: unknown analytic family code 99'):
        _native.solve((99,) + form[1:], T, q, tolerances, -1, 0.0, solver)
    with pytest.raises(ValueError, match=f'family code {WRIST} solves 6 joints, the model has 6 '
                                         r'\(one held\)'):
        _native.candidates(WRIST, ur5e.kernel_pack, T, q, 2, 0.0)
    with pytest.raises(ValueError, match='solve: free joint 9'):
        _native.solve(form, T, q, tolerances, 9, 0.0, 'x')
    with pytest.raises(TypeError, match=r'solve\(\) takes 7 arguments'):
        _native.solve(form, T, q)
    with pytest.raises(TypeError, match='solve: tolerances: expected a tuple of 5 fields'):
        _native.solve(form, T, q, tolerances[:4], -1, 0.0, solver)
    with pytest.raises(TypeError, match='solve: form: expected a tuple of 5 fields'):
        _native.solve(list(form), T, q, tolerances, -1, 0.0, solver)
    with pytest.raises(TypeError, match='solve: plan: expected an ik_plan'):
        _native.solve(form[:4] + ('plan',), T, q, tolerances, -1, 0.0, solver)
    three, other = THREE, CODE['wrist_2_3_parallel']
    plan = _native.ik_plan(other, ur5e.kernel_pack, 6, None)
    with pytest.raises(ValueError, match=f'solve: plan: made for family code {other} of 6 '
                                         'joints'):
        _native.solve(form[:4] + (plan,), T, q, tolerances, -1, 0.0, solver)
    with pytest.raises(ValueError, match=f'ik_plan: family code {three} does not solve 5 joints'):
        _native.ik_plan(three, ur5e.kernel_pack, 5, None)
    with pytest.raises(ValueError, match='ik_plan: axes: not finite'):
        _native.ik_plan(three, ur5e.kernel_pack, 6, (np.full((6, 3), np.nan), np.zeros((6, 3)),
                                                     np.eye(4)))
    with pytest.raises(TypeError, match='ik_plan: axes: expected a tuple of 3 fields'):
        _native.ik_plan(three, ur5e.kernel_pack, 6, (np.zeros((6, 3)),))
    with pytest.raises(TypeError, match='set_ik_result: cls: expected a subclass'):
        _native.set_ik_result(dict, IKStatus.SUCCESS, IKStatus.JOINT_LIMITS)


def test_ik_results_are_built_by_keyword_pickled_and_collected():
    """The compiled base of IKResult: the constructor's defaults and keywords, pickling (the
    IK worker processes send results back), and no leak through reference cycles.
    """
    import gc
    import pickle
    import weakref
    r = IKResult(IKStatus.NO_SOLUTION, np.zeros(3), 0.5, 0.25)
    assert (r.message, r.solutions, r.within_limits, r.iterations, r.solver) == ('', [], [], 0, '')
    assert r.solution_array.shape == (0, 3) and not r.success
    r2 = IKResult(IKStatus.SUCCESS, np.ones(2), 0.0, 0.0, 'ok', solutions=[np.ones(2)],
                  within_limits=[True], iterations=4, solver='numeric')
    back = pickle.loads(pickle.dumps(r2))
    assert back.success and back.solver == 'numeric' and back.iterations == 4
    np.testing.assert_array_equal(back.solution_array, [[1.0, 1.0]])
    with pytest.raises(TypeError):
        IKResult(IKStatus.SUCCESS, np.ones(2))
    with pytest.raises(TypeError):
        IKResult(IKStatus.SUCCESS, np.ones(2), 0.0, 0.0, bogus=1)

    # every reference taken is given back: the class's, the status's, the solver name's
    ur5e = load_robot('ur5e')
    T, solver = kin.end_pose(ur5e, np.full(6, 0.3)), 'analytic:three_parallel'
    args = (ur_form(ur5e), T, np.zeros(6),
            (1e-6, 1e-6, False, False, ORTHONORMALITY_TOL), -1, 0.0, solver)
    counts = [sys.getrefcount(o) for o in (IKResult, IKStatus.SUCCESS, solver)]
    for _ in range(1000):
        assert _native.solve(*args).success
        IKResult(IKStatus.SUCCESS, T, 0.0, 0.0, solver=solver)
    assert [sys.getrefcount(o) for o in (IKResult, IKStatus.SUCCESS, solver)] == counts

    class Box:
        pass

    box = Box()
    cyc = IKResult(IKStatus.SUCCESS, box, 0.0, 0.0)
    box.result = cyc                                            # a cycle through the result
    alive = weakref.ref(box)
    del box, cyc
    gc.collect()
    assert alive() is None
