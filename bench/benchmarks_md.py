"""BENCHMARKS.md sections: replace one ``## `` section in place (the bench scripts' --update)."""

import os

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def update_section(heading, section, path=None):
    """Put ``section`` (text that starts with the line ``heading``) into BENCHMARKS.md:
    in place of the section with that heading, or appended when there is none."""
    path = path or os.path.join(TOP, 'BENCHMARKS.md')
    text = open(path, encoding='utf-8').read() if os.path.exists(path) else '# BENCHMARKS\n'
    start = text.find(heading)
    if start < 0:
        text = text.rstrip('\n') + '\n\n' + section + '\n'
    else:
        end = text.find('\n## ', start + len(heading))
        text = text[:start] + section + ('\n' + text[end:] if end >= 0 else '\n')
    with open(path, 'w', encoding='utf-8') as fh:
        fh.write(text)
