"""The collision area of the native extension (``native/bind/bind_collision.cpp``).

``near_pairs`` poses the shapes that links carry and keeps the pairs whose bounding spheres
come within the padding, for the exact test (coal) in :mod:`dh_kinematics.collision.scene`.
"""

from .._native import near_pairs

__all__ = ['near_pairs']
