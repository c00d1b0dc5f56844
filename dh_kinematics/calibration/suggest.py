"""Where to measure: configurations that make the arm's errors observable (D-optimality).

From a pool of random in-limit configurations (seeded), rows are added one at a time, each the
one that most increases log det(J^T J) of the identification Jacobian J over the parameters
the whole pool can identify (columns scaled to unit length); the first ones are taken so that
J^T J is invertible, then each choice is the rank-one update with the largest gain,
det(I + J_k P J_k^T) with P = (J^T J)^-1 (the matrix determinant lemma).
"""

import numpy as np

from .fit import _Problem, identifiable
from .model import ErrorModel, nominal_arm

#: Candidate configurations the choice is made from.
POOL = 2000


def suggest(robot, count: int, pose: bool = True, seed: int = 0, pool: int = POOL):
    """Return ``count`` joint vectors (count, n) to measure at.

    Within the limits (continuous and wide joints within +-pi).
    """
    if count < 1:
        raise ValueError(f'--suggest: {count} configurations: give at least one')
    rng = np.random.default_rng(seed)
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
    Q = rng.uniform(lo, hi, (max(pool, count), robot.n))
    model = ErrorModel(nominal_arm(robot), robot.joint_names, pose)
    flange = nominal_arm(robot).forward(Q)
    Y = flange[:, :3, 3]
    R = flange[:, :3, :3] if pose else None
    problem = _Problem(model, np.eye(4), np.eye(4), Q, Y, R, 1.0, 1.0)
    x = np.zeros(model.size)
    J = problem.jacobian(x, range(model.size))
    kept, _ = identifiable(J, model.names)
    w = problem.width
    J = J[:, kept]
    J = J / np.linalg.norm(J, axis=0)
    rows = J.reshape(len(Q), w, -1)
    chosen, A = [], 1e-9 * np.eye(J.shape[1])
    for _ in range(count):
        P = np.linalg.inv(A)
        gain = np.linalg.slogdet(np.eye(w)[None] + rows @ P @ np.swapaxes(rows, 1, 2))[1]
        gain[chosen] = -np.inf
        k = int(np.argmax(gain))
        chosen.append(k)
        A = A + rows[k].T @ rows[k]
    return Q[chosen]
