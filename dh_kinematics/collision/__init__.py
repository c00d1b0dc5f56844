"""Collision checking for IK: the robot's URDF geometry, its self-collision pairs, the world.

Over coal (the successor of hpp-fcl): :mod:`.shapes` (URDF ``<collision>`` and world shapes),
:mod:`.links` (every link's pose), :mod:`.pairs` (SRDF ``disable_collisions`` or computed
defaults), :mod:`.scene` (:class:`CollisionScene`), :mod:`.load` (a scene from a robot
description). No ROS.
"""

from .load import collision_scene
from .scene import AttachedObject, CollisionScene, MAX_WORLD_OBJECTS, MAX_WORLD_SHAPES
from .scene import WorldObject
from .shapes import CollisionModelError, make_shape, Shape

__all__ = ['AttachedObject', 'collision_scene', 'CollisionModelError', 'CollisionScene',
           'make_shape', 'MAX_WORLD_OBJECTS', 'MAX_WORLD_SHAPES', 'Shape', 'WorldObject']
