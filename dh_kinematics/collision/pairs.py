"""Which link pairs are not checked: the SRDF's ``disable_collisions``, or computed defaults.

With an SRDF (``robot_description_semantic``, as move_group takes it) its
``<disable_collisions link1 link2 reason/>`` entries are the pairs left out, and every
``<disable_default_collisions link/>`` leaves out that link's pairs. Without one the pairs are
computed as MoveIt's Setup Assistant computes them:

* ``Adjacent``: a link and the nearest link with geometry above it in the tree;
* ``Default``: in collision at the home configuration;
* ``Always``: in collision in every sample;
* ``Never``: in collision in no sample (``samples`` random in-limit configurations, seeded).

The computed set is cached per URDF text, shapes and sample count (``~/.cache/dh_kinematics``;
``XDG_CACHE_HOME``), so a node restarts without sampling again.
"""

import hashlib
import itertools
import json
import math
import os
from typing import Callable, Dict, Optional

import numpy as np

from .shapes import CollisionModelError
from ..urdf_import import robot_xml

#: Random configurations the computed defaults sample (MoveIt's Setup Assistant: 10,000).
DEFAULT_SAMPLES = 2000
#: The cache's format: a new one ignores the old files.
_CACHE_VERSION = 1


class Cancelled(Exception):
    """The computation was cancelled (its ``cancelled()`` became true)."""


def disabled_from_srdf(text: str, links, source: str = 'robot_description_semantic'
                       ) -> Dict[frozenset, str]:
    """Return {frozenset((link1, link2)): reason} of an SRDF; CollisionModelError if malformed."""
    root = robot_xml(text, source, CollisionModelError)
    links = set(links)
    out: Dict[frozenset, str] = {}
    for el in root.iter('disable_collisions'):
        a, b = el.get('link1'), el.get('link2')
        if not a or not b:
            raise CollisionModelError(f'{source}: <disable_collisions> needs link1 and link2 '
                                      f'(got {el.attrib})')
        if a in links and b in links:                   # MoveIt too ignores unknown links
            out[frozenset((a, b))] = el.get('reason') or 'SRDF'
    for el in root.iter('disable_default_collisions'):
        a = el.get('link')
        for b in links - {a}:
            out.setdefault(frozenset((a, b)), 'SRDF default')
    return out


def adjacent_pairs(link_poses, geometry_links) -> Dict[frozenset, str]:
    """Return each geometry link's pair with the nearest geometry link above it: 'Adjacent'."""
    parent = {link_poses.links[c]: link_poses.links[p]
              for c, p in enumerate(link_poses.parent.tolist()) if c}
    has = set(geometry_links)
    out = {}
    for link in geometry_links:
        up = parent.get(link)
        while up is not None and up not in has:
            up = parent.get(up)
        if up is not None:
            out[frozenset((link, up))] = 'Adjacent'
    return out


def _samples(link_poses, n, seed):
    tree = link_poses.tree
    k = len(tree.variables)
    lo = np.clip(np.nan_to_num(tree.lower[:k], neginf=-math.pi), -math.pi, None)
    hi = np.clip(np.nan_to_num(tree.upper[:k], posinf=math.pi), None, math.pi)
    rng = np.random.default_rng(seed)
    for _ in range(n):
        v = np.zeros(link_poses.n_values)
        v[:k] = rng.uniform(lo, hi)
        yield tree.derive_mimic(v, range(k))


def computed_pairs(scene, samples: int = DEFAULT_SAMPLES, seed: int = 0,
                   cancelled: Optional[Callable[[], bool]] = None) -> Dict[frozenset, str]:
    """Return the pairs MoveIt's Setup Assistant would disable for ``scene``'s robot.

    ``scene``: a :class:`~.scene.CollisionScene` with no pairs disabled and no world;
    ``cancelled()`` true (asked every 50 samples) raises :class:`Cancelled`.
    """
    links = scene.geometry_links
    out = adjacent_pairs(scene.link_poses, links)
    for pair in scene.link_contacts(scene.link_poses.home):
        out.setdefault(pair, 'Default')
    counts: Dict[frozenset, int] = {}
    for k, values in enumerate(_samples(scene.link_poses, samples, seed)):
        if cancelled is not None and k % 50 == 0 and cancelled():
            raise Cancelled()
        for pair in scene.link_contacts(values):
            counts[pair] = counts.get(pair, 0) + 1
    for a, b in itertools.combinations(links, 2):
        pair = frozenset((a, b))
        if pair in out:
            continue
        c = counts.get(pair, 0)
        if c == 0:
            out[pair] = 'Never'
        elif c == samples:
            out[pair] = 'Always'
    return out


def _cache_file(key):
    root = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
    return os.path.join(root, 'dh_kinematics', 'collision_pairs', key + '.json')


def cached_computed_pairs(scene, text: str, samples: int = DEFAULT_SAMPLES,
                          log: Optional[Callable[[str], None]] = None,
                          cancelled: Optional[Callable[[], bool]] = None
                          ) -> Dict[frozenset, str]:
    """Return :func:`computed_pairs`, from the cache when it has them; log the counts."""
    h = hashlib.sha256()
    h.update(f'{_CACHE_VERSION} {samples} {scene.padding!r}\n'.encode())
    h.update(text.encode())
    for link, shapes in sorted(scene.link_shapes.items()):
        for s in shapes:
            h.update(repr((link, s.kind, s.size, s.T.round(12).tolist(), s.mesh)).encode())
    path = _cache_file(h.hexdigest()[:32])
    out, cached = None, False
    try:
        with open(path) as f:
            out = {frozenset(p): r for p, r in json.load(f)}
        cached = True
    except (OSError, ValueError, TypeError):
        out = computed_pairs(scene, samples, cancelled=cancelled)
        try:
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path + '.tmp', 'w') as f:
                json.dump(sorted([sorted(p), r] for p, r in out.items()), f)
            os.replace(path + '.tmp', path)
        except OSError:
            pass                                       # a read-only home: computed each time
    if log is not None:
        counts: Dict[str, int] = {}
        for r in out.values():
            counts[r] = counts.get(r, 0) + 1
        n = len(scene.geometry_links)
        log(f'self-collision pairs computed ({samples} samples{", cached" if cached else ""}): '
            f'{n * (n - 1) // 2 - len(out)} checked of {n * (n - 1) // 2}; disabled: ' +
            ', '.join(f'{counts[k]} {k}' for k in sorted(counts)) + f' ({path})')
    return out
