"""The compiled kernels, one facade module per area of the native extension.

The extension :mod:`dh_kinematics._native` is C++17 (sources in ``native/``), built at install
time; its binding is one file per area (``native/bind/bind_<area>.cpp``), and each area has
exactly one module here that imports it: :mod:`.transforms` (ch. 2 conversions),
:mod:`.chain` (A_i, FK, the Jacobian, the packed model's layout), :mod:`.stream` (the values
the node streams, pre-serialized messages) and :mod:`.ik` (the numerical solver and the
closed forms). The rest of the package imports these, never ``_native``.
"""
