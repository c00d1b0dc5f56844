"""The stream area of the native extension (``native/bind/bind_stream.cpp``).

``stream_values`` gives the /tf rows and poses of one joint state (or of a batch) in one call
(:mod:`dh_kinematics.outputs` lays out its arguments); ``patched`` writes such rows and a
stamp into a pre-serialized message (:mod:`dh_kinematics.serialized`); ``link_poses`` every
link of a URDF tree in its root (:mod:`dh_kinematics.collision.links`). Rows are
:data:`VALUE_COLUMNS` wide (x y z, qx qy qz qw).
"""

from .._native import link_poses, patched, stream_values, VALUE_COLUMNS

__all__ = ['VALUE_COLUMNS', 'link_poses', 'patched', 'stream_values']
