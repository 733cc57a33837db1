"""``skintrace reset-trip``'s own logic (no ROS graph): where the limiter's credential
comes from, which services and topics it names, which flag combinations it refuses."""

import io

import pytest

from skintrace_bringup.cli import parse_and_validate
from skintrace_bringup.cli.reset_trip import (limiter_of, limiter_service_name, namespace_of,
                                              read_credential, run)


class Tty(io.StringIO):
    def isatty(self):
        return True


def test_the_credential_is_the_first_line_of_stdin_without_its_line_end():
    assert read_credential(io.StringIO('change-me\nsecond line\n')) == 'change-me'
    assert read_credential(io.StringIO('with spaces  \r\n')) == 'with spaces  '
    assert read_credential(io.StringIO('no newline')) == 'no newline'


@pytest.mark.parametrize('text', ['', '\n', '\r\n'])
def test_no_credential_on_stdin_is_a_one_line_error(text):
    with pytest.raises(ValueError, match='no limiter credential on standard input') as e:
        read_credential(io.StringIO(text))
    assert '\n' not in str(e.value)


def test_on_a_terminal_the_credential_is_typed_at_a_prompt():
    asked = []

    def prompt(p):
        asked.append(p)
        return 'typed'
    assert read_credential(Tty('ignored\n'), prompt=prompt) == 'typed'
    assert asked == ['limiter credential: ']
    with pytest.raises(ValueError):
        read_credential(Tty(''), prompt=lambda p: '')


def test_names_of_the_limiter_beside_a_controller():
    assert namespace_of('/ladrc_controller') == ''
    assert namespace_of('/circuit_2/ladrc_controller') == '/circuit_2'
    assert limiter_of('/ladrc_controller') == ('/temperature_limiter', '/limiter/state')
    assert limiter_of('circuit_2/ladrc_controller') == ('/circuit_2/temperature_limiter',
                                                         '/circuit_2/limiter/state')
    assert limiter_service_name('/circuit_2/temperature_limiter') == \
        '/circuit_2/temperature_limiter/reset'
    with pytest.raises(ValueError, match='not a valid node name'):
        limiter_service_name('/bad name')


def test_the_credential_is_no_flag_and_limiter_and_controller_are_not_both_given():
    _, args = parse_and_validate('reset-trip', ['--limiter'])
    assert args.limiter == '/temperature_limiter' and args.node is None
    _, args = parse_and_validate('reset-trip', ['--limiter', '/c2/temperature_limiter'])
    assert args.limiter == '/c2/temperature_limiter'
    _, args = parse_and_validate('reset-trip', [])
    assert args.limiter is None and args.node is None
    assert not any('credential' in a.dest for a in _parser_actions())
    _, args = parse_and_validate('reset-trip', ['/ladrc_controller', '--limiter'])
    with pytest.raises(ValueError, match='not both'):
        run(args)


def _parser_actions():
    import argparse
    from skintrace_bringup.cli import reset_trip
    p = argparse.ArgumentParser()
    reset_trip.add_arguments(p)
    return p._actions
