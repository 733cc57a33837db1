"""``ros2msg`` schemas for Foxglove channels and services, from the installed interfaces.

Topics use :func:`skintrace_bringup.bag.schema.message_definition`, the text
rosbag2 writes into MCAP schemas (so a live view and a recorded bag parse the
same way). A service has no ``.msg`` for its request and response (rosidl
installs only ``<Srv>.srv`` and ``.idl``): :func:`service_definitions` splits
the ``.srv`` at its ``---`` line and appends each part's dependencies in the
same delimited layout. Pure Python, no rclpy.
"""

from ..bag.schema import (DELIMITER, SchemaNotFoundError, definition_path, message_definition,
                          msg_dependencies, share_dirs, split_type)

__all__ = ['message_definition', 'service_definitions', 'SchemaNotFoundError']


def _sections(text):
    """(name, text) of every delimited dependency section of a full definition."""
    out = []
    for chunk in text.split(DELIMITER)[1:]:
        head, _, body = chunk.partition('\n')
        if head.startswith('MSG: '):
            out.append((head[5:].strip(), body))
    return out


def _with_dependencies(text, package, dirs):
    seen = set()
    out = text
    for dep in msg_dependencies(text, package):
        _, full = message_definition(dep, dirs)
        own = full.split(DELIMITER)[0]
        parts = [(dep, own)] + _sections(full)
        for name, body in parts:
            key = '/'.join(split_type(name))
            if key in seen:
                continue
            seen.add(key)
            out = out.rstrip('\n') + '\n' + DELIMITER + f'MSG: {name}\n' + body
    return out


def service_definitions(service_type, dirs=None):
    """((request name, text), (response name, text)) of ``pkg/srv/Type`` as ros2msg.

    The names are ``pkg/srv/Type_Request`` and ``pkg/srv/Type_Response`` (what
    the Foxglove app and Lichtblick derive from the service type when none is
    given). Raises SchemaNotFoundError when the ``.srv`` (or a dependency) is
    not installed.
    """
    dirs = share_dirs() if dirs is None else list(dirs)
    pkg, ns, name = split_type(service_type)
    path = definition_path(f'{pkg}/{ns}/{name}', dirs, ext='.srv')
    if path is None:
        raise SchemaNotFoundError(f'no .srv definition of {service_type} under '
                                  f'{", ".join(dirs) or "(no share directories)"}')
    with open(path, encoding='utf-8') as f:
        text = f.read()
    request, sep, response = _split_srv(text)
    if not sep:
        raise SchemaNotFoundError(f'{path}: no "---" line between request and response')
    base = f'{pkg}/{ns}/{name}'
    return ((f'{base}_Request', _with_dependencies(request, pkg, dirs)),
            (f'{base}_Response', _with_dependencies(response, pkg, dirs)))


def _split_srv(text):
    lines = text.splitlines(keepends=True)
    for i, line in enumerate(lines):
        if line.strip() == '---':
            return ''.join(lines[:i]), True, ''.join(lines[i + 1:])
    return text, False, ''
