"""A :class:`~.scene.CollisionScene` from a robot description (URDF text, optional SRDF)."""

from typing import Callable, Optional

from .links import LinkPoses
from .pairs import cached_computed_pairs, DEFAULT_SAMPLES, disabled_from_srdf
from .scene import CollisionScene
from .shapes import link_shapes_from_urdf


def collision_scene(description, srdf: str = '', padding: float = 0.0,
                    urdf_path: Optional[str] = None, samples: int = DEFAULT_SAMPLES,
                    log: Optional[Callable[[str], None]] = None,
                    cancelled: Optional[Callable[[], bool]] = None) -> CollisionScene:
    """Return the collision scene of a URDF :class:`~dh_kinematics.description.Description`.

    Every link's ``<collision>`` shapes (meshes found through ``urdf_path``, :mod:`.shapes`);
    the pairs left out from ``srdf`` (SRDF text) when given, else computed
    (:mod:`.pairs`, cached; ``cancelled()`` true stops the sampling: ``pairs.Cancelled``);
    ``padding`` metres. A YAML robot has no URDF links: ValueError.
    Errors name the link, the field and the value (CollisionModelError, a ValueError).
    """
    poses = LinkPoses(description)
    shapes = link_shapes_from_urdf(description.urdf, urdf_path, description.source)
    if srdf:
        return CollisionScene(poses, shapes, disabled_from_srdf(srdf, poses.links), padding)
    bare = CollisionScene(poses, shapes, {}, padding)
    return CollisionScene(poses, shapes, cached_computed_pairs(bare, description.urdf,
                                                               samples, log, cancelled),
                          padding)
