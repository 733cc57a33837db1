"""The one rosbags typestore of the project: ROS 2 Jazzy types plus skintrace_msgs.

:func:`typestore_for` is the only place that builds a ``rosbags`` typestore
with the project's interfaces (the identification reader, the bag tests and
the recorder tests all use it). skintrace_msgs types come from the definitions
stored in a bag when given, else from the installed ``.msg`` files (the
``share`` directories of ``AMENT_PREFIX_PATH``, see :mod:`.schema`), else from
the source tree (a checkout that was not built).
"""

import os
from pathlib import Path

from .schema import share_dirs

#: Type prefix of the project's interfaces.
PROJECT_TYPES = 'skintrace_msgs/msg/'


def msg_dirs():
    """Directories that hold the skintrace_msgs ``.msg`` files, installed first."""
    dirs = [os.path.join(share, 'skintrace_msgs', 'msg') for share in share_dirs()]
    here = Path(__file__).resolve()
    for up in here.parents:
        cand = up / 'src' / 'skintrace_msgs' / 'msg'
        if cand.is_dir():
            dirs.append(str(cand))
            break
    return [d for d in dirs if os.path.isdir(d)]


def typestore_for(definitions=()):
    """A rosbags typestore: Jazzy types + skintrace_msgs.

    Parameters
    ----------
    definitions : iterable of (type_name, ros2msg_text)
        Definitions stored in a bag (MCAP schema text of a topic); types the
        Jazzy store lacks are taken from here first, the rest of the project's
        types from the ``.msg`` files (:func:`msg_dirs`).

    Returns
    -------
    rosbags.typesys.store.Typestore
    """
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for type_name, text in definitions:
        if type_name in ts.fielddefs or type_name in types or not text:
            continue
        parsed = get_types_from_msg(text, type_name)
        types.update({k: v for k, v in parsed.items() if k not in ts.fielddefs})
    for d in msg_dirs()[:1]:
        for name in sorted(os.listdir(d)):
            if not name.endswith('.msg'):
                continue
            type_name = PROJECT_TYPES + name[:-4]
            if type_name in ts.fielddefs or type_name in types:
                continue
            with open(os.path.join(d, name), encoding='utf-8') as fh:
                types.update(get_types_from_msg(fh.read(), type_name))
    if types:
        ts.register(types)
    return ts


__all__ = ['typestore_for', 'msg_dirs', 'PROJECT_TYPES']
