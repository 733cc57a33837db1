"""The graph session's start-up limits (pure: no processes, no ROS): a released
circuit that never publishes its first sample ends the run with that reason
(GraphSession.first_sample_overdue; lockstep waits for every answer, so without the
deadline a plant that the middleware never connected to its subscribers kept ``up``
waiting for ever), and a graph of more DDS participants than LOCALHOST discovery
reaches is refused before it starts."""

from types import SimpleNamespace

from skintrace_bringup.graph_session import GraphSession
from skintrace_bringup.launch_file import NodeSpec
from skintrace_bringup.runner import Proc

LIMIT = GraphSession.FIRST_SAMPLE_TIMEOUT_S


def _proc(executable, ns, started_at, respawn_at=None):
    spec = NodeSpec(package='p', executable=executable, namespace=ns)
    return Proc(spec=spec, popen=None, log_path='', started_at=started_at,
                respawn_at=respawn_at)


def _session(procs, circuits, released=100.0, watch=True):
    s = GraphSession.__new__(GraphSession)
    s.marks = {} if released is None else {'released': released}
    s.container = None
    s.watch = watch
    s.group = SimpleNamespace(procs=procs, poll=lambda: [], note_acted=lambda p: None)
    s.monitor = SimpleNamespace(circuits=circuits, drain=lambda: None)
    s._records = circuits
    s._finite_execs = None
    s.exit_hooks, s.tick_hooks = [], []
    s.end_on_first = False
    return s


def _circuits(*spec):
    return [{'ns': ns, 'states': {0: ()} if seen else {}} for ns, seen in spec]


def _two_circuits(started_at=50.0, respawn_at=None):
    procs = [_proc('pipe_plant', '/circuit_1', 50.0), _proc('ladrc_controller', '/circuit_1', 50.0),
             _proc('pipe_plant', '/circuit_2', started_at, respawn_at),
             _proc('ladrc_controller', '/circuit_2', 50.0)]
    return procs


def test_a_silent_circuit_is_named_once_the_deadline_has_passed():
    s = _session(_two_circuits(), _circuits(('/circuit_1', True), ('/circuit_2', False)))
    assert s.first_sample_overdue(now=100.0 + LIMIT) is None        # at the deadline
    text = s.first_sample_overdue(now=100.0 + LIMIT + 0.1)
    assert text is not None and text.startswith('/circuit_2: no sample within')


def test_every_circuit_with_a_sample_is_never_overdue():
    s = _session(_two_circuits(), _circuits(('/circuit_1', True), ('/circuit_2', True)))
    assert s.first_sample_overdue(now=100.0 + 10 * LIMIT) is None


def test_a_restarted_or_respawning_process_moves_its_circuits_deadline():
    restarted = _session(_two_circuits(started_at=150.0),
                         _circuits(('/circuit_1', True), ('/circuit_2', False)))
    assert restarted.first_sample_overdue(now=150.0 + LIMIT) is None
    assert restarted.first_sample_overdue(now=150.0 + LIMIT + 0.1) is not None
    due = _session(_two_circuits(respawn_at=170.0),
                   _circuits(('/circuit_1', True), ('/circuit_2', False)))
    assert due.first_sample_overdue(now=170.0 + LIMIT) is None


def test_no_deadline_before_the_release_or_without_a_plant_or_monitor():
    circuits = _circuits(('', False))
    plant = [_proc('pipe_plant', '', 0.0)]
    assert _session(plant, circuits, released=None).first_sample_overdue(now=1e6) is None
    assert _session([_proc('bag_player', '', 0.0)], circuits).first_sample_overdue(
        now=1e6) is None
    assert _session(plant, circuits, watch=False).first_sample_overdue(now=1e6) is None
    one = _session(plant, circuits).first_sample_overdue(now=1e6)
    assert one.startswith('the circuit: no sample within')


def test_a_graph_of_more_participants_than_localhost_discovery_reaches_is_refused():
    """Under ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST only LOCALHOST_PARTICIPANTS can
    discover each other: a larger graph is refused before any process starts."""
    import pytest
    from skintrace_bringup.graph_session import GraphFailure, LOCALHOST_PARTICIPANTS
    s = GraphSession.__new__(GraphSession)
    s.marks = {}
    s.specs = [NodeSpec(package='p', executable='n', namespace=f'/c{i}')
               for i in range(LOCALHOST_PARTICIPANTS)]       # and the runner's own
    s.group = None      # start() must not get as far as the processes
    with pytest.raises(GraphFailure, match='--container'):
        s.start()


def test_the_run_loop_ends_with_the_overdue_circuit():
    """run_until_done itself stops on the deadline (not only the check alone): the
    plants run on, so nothing else would end this loop."""
    import time
    released = time.monotonic() - LIMIT - 1.0
    procs = _two_circuits(started_at=released - 1.0)
    for p in procs:
        p.started_at = min(p.started_at, released - 1.0)
    s = _session(procs, _circuits(('/circuit_1', True), ('/circuit_2', False)),
                 released=released)
    s.marks['start'] = released
    failure = s.run_until_done(timeout_s=30.0)
    assert failure is not None and failure.startswith('/circuit_2: no sample within'), failure


# --- the release of many real-time plants ------------------------------------------------------
class _FakePlant:
    """A plant's parameter client: answers get/set, keeps what was set and when."""

    def __init__(self, mode, log, clock):
        self.got = {'sample_period_s': 10.0, 'duration_s': 0.0, 'mode': mode,
                    'real_time_factor': 1.0}
        self.log, self.clock = log, clock

    def get(self, names):
        return {n: self.got[n] for n in names}

    def set(self, change):
        self.clock[0] += 0.01                      # every request takes 10 ms
        self.log.append((self.clock[0], dict(change)))
        return {n: (True, '') for n in change}


class _Released(GraphSession):
    plant_names = property(lambda self: self.names)


def _release(mode, plants=5, monkeypatch=None):
    clock = [1000.0]
    monkeypatch.setattr('skintrace_bringup.graph_session.time.monotonic', lambda: clock[0])
    logs = [[] for _ in range(plants)]
    clients = {f'/circuit_{i + 1}/pipe_plant': _FakePlant(mode, logs[i], clock)
               for i in range(plants)}
    s = _Released.__new__(_Released)
    s.marks, s.release_overlap, s.names = {}, False, list(clients)
    s.info = [{'recording': False} for _ in range(plants)]
    s.monitor = SimpleNamespace(param_client=lambda name: clients[name])
    s.release()
    return logs


def test_real_time_plants_start_after_the_last_release_spread_over_one_period(monkeypatch):
    logs = _release('realtime', monkeypatch=monkeypatch)
    releases = [next(t + c['start_delay_s'] for t, c in log if 'paused' in c) for log in logs]
    last_request = max(t for log in logs for t, _ in log)
    # every first sample after the last request; one period (10 s wall at 1x) shared out
    assert min(releases) > last_request
    gaps = [b - a for a, b in zip(releases, releases[1:])]
    assert all(abs(g - 10.0 / 5) < 1e-9 for g in gaps)


def test_a_lockstep_plant_or_a_single_one_is_released_at_once(monkeypatch):
    for mode, n in (('lockstep', 5), ('realtime', 1)):
        logs = _release(mode, plants=n, monkeypatch=monkeypatch)
        assert all('start_delay_s' not in c for log in logs for _, c in log)


def test_a_monitor_teardown_that_blocks_is_left_behind_after_the_deadline():
    import threading
    import time
    release = threading.Event()
    s = GraphSession.__new__(GraphSession)
    s.close_overran = False
    s.monitor = SimpleNamespace(close=lambda: release.wait(30.0))
    s.CLOSE_TIMEOUT_S = 0.2
    t0 = time.monotonic()
    s.close()
    assert s.close_overran and s.monitor is None and time.monotonic() - t0 < 5.0
    release.set()
    s2 = GraphSession.__new__(GraphSession)
    s2.close_overran = False
    s2.monitor = SimpleNamespace(close=lambda: None)
    s2.close()
    assert not s2.close_overran
