"""Pieces of the fault campaign (``bench/bench_faults.py``) that need no ROS: the
CPU hog the faults run under, one hog shared by circuits run side by side, and
the faults shared out over those circuits."""

import os
import subprocess
import sys
import threading


class Hog:
    """One busy-looping process per core (started and stopped by the campaign)."""

    def __init__(self, n=None):
        self.n = n or os.cpu_count() or 2
        self.procs = []

    def __enter__(self):
        self.procs = []
        for _ in range(self.n):
            self.procs.append(subprocess.Popen([sys.executable, '-c', 'while True: pass'],
                                               start_new_session=True))
        return self

    def __exit__(self, *exc):
        for p in self.procs:
            p.kill()
        for p in self.procs:
            p.wait(10)


class SharedHog:
    """One :class:`Hog` for circuits run side by side (``--circuits``): it starts once
    every circuit still running has settled (each calls ``__enter__`` then, and waits
    for it), and stops when the last circuit is done (``__exit__``; a circuit that
    failed before it settled leaves without waiting)."""

    def __init__(self, hog, parties):
        self.hog, self.n = hog, hog.n
        self.total = parties               # circuits in all
        self.parties, self.arrived, self.exited, self.started = parties, 0, 0, False
        self.entered = set()
        self.cv = threading.Condition()

    def _start_if_all_in(self):
        if not self.started and self.arrived >= self.parties:
            self.hog.__enter__()
            self.started = True
            self.cv.notify_all()

    def __enter__(self):
        with self.cv:
            self.entered.add(threading.get_ident())
            self.arrived += 1
            self._start_if_all_in()
            self.cv.wait_for(lambda: self.started)
        return self

    def __exit__(self, *exc):
        with self.cv:
            self.exited += 1
            if threading.get_ident() not in self.entered:
                self.parties -= 1          # never settled: the others do not wait for it
                self._start_if_all_in()
            if self.exited == self.total and self.started:
                self.hog.__exit__(None, None, None)


def split_counts(counts, circuits):
    """``counts`` (fault -> cycles) shared out over ``circuits`` as evenly as can be."""
    return [{f: n // circuits + (1 if i < n % circuits else 0) for f, n in counts.items()}
            for i in range(circuits)]
