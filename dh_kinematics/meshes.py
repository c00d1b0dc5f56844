"""Where a URDF's mesh files are: package://, file:// and relative URIs (no ROS needed)."""

import os


def resolve_mesh_path(uri, urdf_path):
    """Return the file of a URDF mesh ``uri`` (package://, file:// or relative).

    ``package://PKG/rest`` is looked for in a directory named PKG above the URDF file (a
    description package's own layout), then in the share directories of AMENT_PREFIX_PATH and
    ROS_PACKAGE_PATH; the URI unchanged when none has it.
    """
    here = os.path.dirname(os.path.abspath(urdf_path))
    if uri.startswith('file://'):
        return uri[len('file://'):]
    if not uri.startswith('package://'):
        return uri if os.path.isabs(uri) else os.path.join(here, uri)
    pkg, _, rest = uri[len('package://'):].partition('/')
    d = here
    while True:
        if os.path.basename(d) == pkg and os.path.exists(os.path.join(d, rest)):
            return os.path.join(d, rest)
        parent = os.path.dirname(d)
        if parent == d:
            break
        d = parent
    roots = [os.path.join(p, 'share') for p in os.environ.get('AMENT_PREFIX_PATH', '').split(
        os.pathsep) if p] + [p for p in os.environ.get('ROS_PACKAGE_PATH', '').split(os.pathsep)
                             if p]
    for root in roots:
        if os.path.exists(os.path.join(root, pkg, rest)):
            return os.path.join(root, pkg, rest)
    return uri
