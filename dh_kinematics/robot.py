"""The robot model: an immutable DH table with joint limits and fixed base / tool transforms.

Built by :mod:`dh_kinematics.robot_yaml` from a YAML file, or directly in code. Everything is
in SI units (metres, radians) here; degrees and millimetres exist only in the YAML file.
"""

from dataclasses import dataclass, field
import math
from typing import Optional, Tuple

import numpy as np

from .kernels.chain import first_bad, pack

REVOLUTE = 'revolute'
PRISMATIC = 'prismatic'
STANDARD = 'standard'
MODIFIED = 'modified'


class RobotModelError(ValueError):
    """A robot description is invalid; the message names the file, joint and field."""


@dataclass(frozen=True)
class Joint:
    """One row of the DH table (Spong eq. 3.10) plus the joint's limits.

    Under the standard convention (Spong) ``a`` and ``alpha`` are a_i, alpha_i of link i; under
    the modified convention (Craig) they are a_{i-1}, alpha_{i-1}. For a revolute joint
    theta_i = q_i + theta and d_i = d; for a prismatic joint d_i = q_i + d and theta_i = theta.
    """

    name: str
    type: str
    a: float
    alpha: float
    d: float
    theta: float
    lower: float
    upper: float
    frame: str
    velocity: Optional[float] = None

    @property
    def is_prismatic(self):
        """True for a prismatic joint (q_i = d_i, eq. 3.1)."""
        return self.type == PRISMATIC


def _exact_cos_sin(angle):
    """Return cos and sin of a DH twist, exact (0, +-1) at multiples of pi/2 as in the book."""
    k = angle / (np.pi / 2)
    if abs(k - round(k)) < 1e-12:
        return [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][int(round(k)) % 4]
    return float(np.cos(angle)), float(np.sin(angle))


def _frozen(a):
    a = np.array(a, dtype=np.float64)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Robot:
    """An immutable serial robot described by DH parameters.

    Attributes
    ----------
    name : str
    convention : str
        ``'standard'`` (Spong eq. 3.10) or ``'modified'`` (Craig).
    joints : tuple of Joint
        In chain order; joint i moves frame i.
    base_frame : str
        Name of frame 0.
    world_frame : str
        Name of the frame that ``T_world_base`` is relative to.
    T_world_base : ndarray (4, 4) or None
        Fixed transform of frame 0 in the world frame.
    T_n_tool : ndarray (4, 4) or None
        Fixed transform of the tool frame in frame n.
    tool_frame : str or None
    source : str
        Where the model came from (a path, or ``'<string>'``); used in error messages.

    """

    name: str
    convention: str
    joints: Tuple[Joint, ...]
    base_frame: str = 'base_link'
    world_frame: str = 'world'
    T_world_base: Optional[np.ndarray] = None
    T_n_tool: Optional[np.ndarray] = None
    tool_frame: Optional[str] = None
    source: str = '<code>'
    description: str = ''
    # Arrays for the compiled kernels, derived once in __post_init__.
    params: np.ndarray = field(init=False, repr=False, compare=False)
    kernel_pack: np.ndarray = field(init=False, repr=False, compare=False)
    q_shape: tuple = field(init=False, repr=False, compare=False)
    #: Lower and upper joint limits, shape (n,); boolean mask of prismatic joints.
    lower: np.ndarray = field(init=False, repr=False, compare=False)
    upper: np.ndarray = field(init=False, repr=False, compare=False)
    is_prismatic: np.ndarray = field(init=False, repr=False, compare=False)
    #: The middle of the limits, read-only (the default IK seed; :attr:`q_middle` is a copy).
    q_mid: np.ndarray = field(init=False, repr=False, compare=False)
    #: Upper bound of the distance from o_0 to the end frame's origin over the joint limits,
    #: metres: the sum of the links' reaches hypot(a_i, |d_i|) plus the tool offset.
    reach: float = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.convention not in (STANDARD, MODIFIED):
            raise RobotModelError(f'{self.source}: robot.convention: {self.convention!r} is not '
                                  "'standard' or 'modified'")
        if not self.joints:
            raise RobotModelError(f'{self.source}: joints: a robot needs at least one joint')
        object.__setattr__(self, 'joints', tuple(self.joints))
        for key in ('T_world_base', 'T_n_tool'):
            v = getattr(self, key)
            if v is not None:
                object.__setattr__(self, key, _frozen(v))
        if (self.T_n_tool is None) != (self.tool_frame is None):
            raise RobotModelError(f'{self.source}: robot.tool_frame: needed exactly when a '
                                  'tool transform is given')
        names = [self.base_frame] + [j.frame for j in self.joints] + \
            ([self.tool_frame] if self.tool_frame else []) + \
            ([self.world_frame] if self.T_world_base is not None else [])
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise RobotModelError(f'{self.source}: frame names must be unique, repeated: {dup}')
        jn = [j.name for j in self.joints]
        dup = sorted({n for n in jn if jn.count(n) > 1})
        if dup:
            raise RobotModelError(f'{self.source}: joint names must be unique, repeated: {dup}')
        rows = []
        for j in self.joints:
            ca, sa = _exact_cos_sin(j.alpha)
            rows.append([j.a, ca, sa, j.d, j.theta, 1.0 if j.is_prismatic else 0.0])
        object.__setattr__(self, 'params', _frozen(rows))
        has_tool = self.T_n_tool is not None
        object.__setattr__(self, 'kernel_pack', _frozen(pack(
            self.params, self.convention == MODIFIED,
            self.T_n_tool if has_tool else np.eye(4), has_tool)))
        object.__setattr__(self, 'q_shape', (len(self.joints),))
        object.__setattr__(self, 'lower', _frozen([j.lower for j in self.joints]))
        object.__setattr__(self, 'upper', _frozen([j.upper for j in self.joints]))
        mask = np.array([j.is_prismatic for j in self.joints])
        mask.setflags(write=False)
        object.__setattr__(self, 'is_prismatic', mask)
        object.__setattr__(self, 'q_mid', _frozen((self.lower + self.upper) / 2))
        reach = sum(math.hypot(j.a, max(abs(j.d), abs(j.d + j.lower), abs(j.d + j.upper))
                               if j.is_prismatic else abs(j.d)) for j in self.joints)
        if has_tool:
            reach += float(np.linalg.norm(self.T_n_tool[:3, 3]))
        object.__setattr__(self, 'reach', reach)

    #: What the solvers keep on a robot object, derived from the model (the closed forms' plan
    #: holds a compiled object): left out of a pickle, derived again where it is unpickled.
    _DERIVED = ('_ik_plan', '_ik_call', '_ik_free_call', '_axes_at_zero')

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k not in self._DERIVED}

    def __setstate__(self, state):
        # unpickled arrays come back writable: keep the model immutable in every process
        for v in state.values():
            if isinstance(v, np.ndarray):
                v.setflags(write=False)
        self.__dict__.update(state)

    # -- derived views ---------------------------------------------------------------------
    @property
    def n(self):
        """Number of joints (degrees of freedom)."""
        return len(self.joints)

    @property
    def joint_names(self):
        """Joint names in chain order."""
        return tuple(j.name for j in self.joints)

    @property
    def frame_names(self):
        """Names of the frames returned by FK: frame 0 (base) .. frame n, then the tool."""
        return (self.base_frame,) + tuple(j.frame for j in self.joints) + \
            ((self.tool_frame,) if self.tool_frame else ())

    @property
    def modified(self):
        """True for Craig's modified DH convention."""
        return self.convention == MODIFIED

    def joint_index(self, name):
        """Return the index of joint ``name``; RobotModelError if the robot has no such joint."""
        for i, j in enumerate(self.joints):
            if j.name == name:
                return i
        raise RobotModelError(f'{self.name}: no joint named {name!r} (joints: '
                              f'{", ".join(self.joint_names)})')

    def frame_index(self, name):
        """Return the index of frame ``name`` in :attr:`frame_names`."""
        try:
            return self.frame_names.index(name)
        except ValueError:
            raise RobotModelError(f'{self.name}: no frame named {name!r} (frames: '
                                  f'{", ".join(self.frame_names)})') from None

    @property
    def n_frames(self):
        """Number of frames FK returns: frame 0 .. frame n, plus the tool frame."""
        return len(self.frame_names)

    # -- joint limits ----------------------------------------------------------------------
    @property
    def q_middle(self):
        """The middle of the joint limits, (n,): the default IK seed (a writable copy)."""
        return self.q_mid.copy()

    @property
    def q_home(self):
        """Zero clipped into the joint limits, (n,): the configuration kernels are warmed at."""
        return np.clip(np.zeros(self.n), self.lower, self.upper)

    def check_joint_vector(self, q, name='q'):
        """Return q as float64 ``(..., n)``; ValueError for a wrong length or non-finite values."""
        if type(q) is np.ndarray and q.dtype == np.float64 and q.shape == self.q_shape and \
                first_bad(q) < 0:
            return q                                 # the common case, ~0.3 us
        q = np.asarray(q, dtype=np.float64)
        if q.ndim == 0 or q.shape[-1] != self.n:
            raise ValueError(f'{name}: expected {self.n} joint values for {self.name} '
                             f'({", ".join(self.joint_names)}), got shape {q.shape}')
        if not np.isfinite(q).all():
            i = tuple(np.argwhere(~np.isfinite(q))[0].tolist())
            raise ValueError(f'{name}: joint {self.joints[i[-1]].name!r} is {q[i]} (not finite)')
        return q

    def within_limits(self, q, tol=0.0):
        """Return True where every joint of q, shape ``(..., n)``, is within its limits."""
        q = self.check_joint_vector(q)
        return ((q >= self.lower - tol) & (q <= self.upper + tol)).all(axis=-1)

    def limit_violations(self, q, tol=0.0):
        """Describe each joint of a single q outside its limits, e.g. ``"elbow: 3.2 > 3.14"``."""
        q = self.check_joint_vector(q)
        if q.ndim != 1:
            raise ValueError(f'q: expected one joint vector of shape ({self.n},), got {q.shape}')
        out = []
        for j, v in zip(self.joints, q):
            if v < j.lower - tol:
                out.append(f'{j.name}: {v:.6g} < lower limit {j.lower:.6g}')
            elif v > j.upper + tol:
                out.append(f'{j.name}: {v:.6g} > upper limit {j.upper:.6g}')
        return out

    def clip_to_limits(self, q):
        """Return q clipped into the joint limits."""
        return np.clip(self.check_joint_vector(q), self.lower, self.upper)
