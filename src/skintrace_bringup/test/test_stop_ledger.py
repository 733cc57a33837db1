"""stop_ledger: stops appended by parallel writers stay whole lines; the summary
counts the stops over the 2 s target and the escalated ones; unset, nothing is
written. Pure (no ROS)."""

import json
import threading

from skintrace_bringup import stop_ledger


def test_nothing_is_written_without_the_environment_variable(tmp_path, monkeypatch):
    monkeypatch.delenv(stop_ledger.ENV, raising=False)
    monkeypatch.chdir(tmp_path)
    stop_ledger.record('pipe_plant', 0.1, 0, False)
    assert list(tmp_path.iterdir()) == []


def test_parallel_stops_are_whole_lines_and_summarised(tmp_path, monkeypatch):
    path = tmp_path / 'stops.jsonl'
    monkeypatch.setenv(stop_ledger.ENV, str(path))

    def writer(i):
        for k in range(50):
            stop_ledger.record(f'node{i}_{k}', 0.01 * k, 0, False)

    threads = [threading.Thread(target=writer, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    stop_ledger.record('slow_node', 2.5, 0, False)
    stop_ledger.record('hung_node', None, -9, True)
    lines = path.read_text().splitlines()
    assert len(lines) == 202
    assert all(json.loads(line)['signal'] == 'SIGINT' for line in lines)
    summary, text = stop_ledger.summarise(stop_ledger.read(str(path)))
    assert summary['stops'] == 202
    assert summary['slowest_s'] == 2.5
    assert summary['over_target'] == 2          # 2.5 s, and the one that never stopped
    assert summary['escalated'] == 1
    assert 'over 2 s: 2' in text[0] and 'escalated (SIGTERM/SIGKILL needed): 1' in text[0]
    assert text[1].startswith('  hung_node')     # the worst first
