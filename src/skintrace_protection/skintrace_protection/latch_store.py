"""The limiter's latch kept across a restart of its process (pure: a small text file).

A limiter process that dies while it holds a trip must not come back armed, and
one that was killed (not stopped) must not come back armed either: the
heating stays off until an operator has reset it. The file holds one line:

``running``
    the limiter is armed and runs; found at start-up it means the process ended
    without a clean stop: it starts latched with cause ``restart``;
``tripped:<cause>``
    a latched trip; found at start-up it is latched again.

No file: a first start, or a clean stop while armed (the file is removed), and
the limiter arms on its first valid reading. An unreadable file counts as
``restart`` (fail safe).
"""

import os


class LatchStore:
    """See the module doc; ``path`` '' keeps nothing (every start is a first start)."""

    def __init__(self, path):
        self.path = str(path or '')

    def load(self):
        """The cause to start latched with, or None."""
        if not self.path or not os.path.exists(self.path):
            return None
        try:
            with open(self.path, encoding='utf-8') as fh:
                text = fh.read().strip()
        except OSError:
            return 'restart'
        if text.startswith('tripped:') and text[len('tripped:'):]:
            return text[len('tripped:'):]
        return 'restart'

    def _write(self, text):
        if not self.path:
            return
        tmp = self.path + '.tmp'
        with open(tmp, 'w', encoding='utf-8') as fh:
            fh.write(text + '\n')
        os.replace(tmp, self.path)

    def armed(self):
        self._write('running')

    def tripped(self, cause):
        self._write(f'tripped:{cause}')

    def clean_stop(self, mode):
        """A clean stop: an armed limiter leaves nothing behind, a tripped one its trip."""
        if self.path and mode != 'tripped' and os.path.exists(self.path):
            os.remove(self.path)


__all__ = ['LatchStore']
