"""A ``.xacro`` robot expanded to URDF text with ROS's own ``xacro`` (from PyPI), no ROS needed.

``$(find pkg)`` resolves through the ament index (``AMENT_PREFIX_PATH``), as ``xacro`` does on a
ROS install; ``$(arg name)`` takes the ``name:=value`` arguments. The text is what the ``xacro``
command prints for the same file and arguments. Every failure is one :class:`XacroError` line
naming the file and the cause (a missing argument, an unknown package, malformed XML).
"""

import re
import threading
from typing import Dict, Sequence

from .robot import RobotModelError

# xacro keeps its file stack and substitution arguments in module globals
_LOCK = threading.Lock()


class XacroError(RobotModelError):
    """A xacro file that cannot be expanded; the message is one line naming file and cause."""


def parse_xacro_args(entries: Sequence[str]) -> Dict[str, str]:
    """Return {name: value} of ``['name:=value', ...]``; XacroError names a bad entry."""
    out = {}
    for e in entries or ():
        name, sep, value = str(e).partition(':=')
        if not sep or not name.strip():
            raise XacroError(f"xacro argument {e!r} is not 'name:=value'")
        out[name.strip()] = value
    return out


def _one_line(exc) -> str:
    inner = exc
    while getattr(inner, 'exc', None) is not None:      # xacro wraps the cause, maybe twice
        inner = inner.exc
    kind = type(inner).__name__
    if kind == 'ArgException':
        name = inner.args[0] if inner.args else '?'
        return f'$(arg {name}): argument {name!r} not given (pass {name}:=value)'
    if kind == 'PackageNotFoundError':
        found = re.search(r"package '([^']*)'", str(inner))
        name = found.group(1) if found else ' '.join(str(inner).split())
        return f'$(find {name}): no package {name!r} in the ament index (AMENT_PREFIX_PATH)'
    if kind == 'ModuleNotFoundError' and 'ament_index' in str(inner):
        return '$(find ...) needs the ament index (ament_index_python: a ROS install)'
    return ' '.join(str(exc).split()) or type(exc).__name__


def expand_xacro(path: str, args: Sequence[str] = ()) -> str:
    """Return the URDF text of the xacro file ``path`` with ``args`` (``name:=value``)."""
    mappings = parse_xacro_args(args)
    try:
        import xacro
    except ImportError:
        raise XacroError(f'{path}: expanding a .xacro file needs the xacro package '
                         '(pip install xacro)') from None
    with _LOCK:
        try:
            doc = xacro.process_file(path, mappings=mappings)
            return doc.toprettyxml(indent='  ')
        except Exception as exc:  # noqa: B902 -- xacro raises many kinds; each becomes one line
            raise XacroError(f'{path}: xacro: {_one_line(exc)}') from None
        finally:
            # process_file leaves its stacks half full after an error
            xacro.init_stacks(None)
