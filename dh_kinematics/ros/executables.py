"""The package's executables as commands: installed in the ament prefix, else ``python -m``."""

import os
import sys

#: Executable name -> the module it runs.
MODULES = {'dh_kinematics_node': 'dh_kinematics.ros.main',
           'demo_joint_states': 'dh_kinematics.ros.demo'}


def command(name):
    """Return the argv prefix that runs executable ``name`` (``dh_kinematics_node``, ...)."""
    try:
        from ament_index_python.packages import get_package_prefix
        path = os.path.join(get_package_prefix('dh_kinematics'), 'lib', 'dh_kinematics', name)
        if os.access(path, os.X_OK):
            return [path]
    except Exception:  # noqa: B902 -- not installed in an ament prefix: run the module
        pass
    return [sys.executable, '-m', MODULES[name]]
