"""The flags that set a node parameter take the range of the parameter schema: a value
just inside the schema's range passes the checks, one just outside is refused with one
line naming the flag (the same value `up` would give the node)."""

import pytest

from skintrace_bringup.cli import parse_and_validate
from skintrace_control.commander_params import FREQUENCY_COMMANDER
from skintrace_plant.plant_params import F_MAX_HZ, PIPE_PLANT, SAMPLE_PERIOD_S

CASES = [
    ('simulate', '--sample-period-s', SAMPLE_PERIOD_S),
    ('simulate', '--f-max-hz', F_MAX_HZ),
    ('simulate', '--noise-c', PIPE_PLANT['noise_std_c']),
    ('simulate', '--slew-hz-per-s', FREQUENCY_COMMANDER['slew_rate_hz_per_s']),
    ('commission', '--noise-c', PIPE_PLANT['noise_std_c']),
]
#: a short run, so that the memory estimate never decides (h = 1 ms over 100 s)
SHORT = {'simulate': ['--duration-s', '100'], 'commission': []}


@pytest.mark.parametrize('verb, flag, spec', CASES, ids=[f'{v} {f}' for v, f, _ in CASES])
def test_a_parameter_flag_takes_the_schemas_range(verb, flag, spec):
    for inside in (spec.lo, spec.hi):
        parse_and_validate(verb, [flag, repr(float(inside))] + SHORT[verb])
    for outside in (spec.lo - 0.5 * max(abs(spec.lo), 1e-3), spec.hi * 1.5 + 1.0):
        with pytest.raises(ValueError) as err:
            parse_and_validate(verb, [flag, repr(float(outside))] + SHORT[verb])
        assert str(err.value).startswith(f'{flag} must lie in [')
        assert '\n' not in str(err.value)


@pytest.mark.parametrize('verb', ['simulate', 'commission'])
def test_the_noise_seed_takes_the_plant_nodes_range(verb):
    """``--seed`` is the plant's ``noise_seed``: the largest seed the node takes passes,
    one more is refused in process as the node would refuse it in a graph."""
    spec = PIPE_PLANT['noise_seed']
    parse_and_validate(verb, ['--seed', str(int(spec.hi))] + SHORT[verb])
    with pytest.raises(ValueError) as err:
        parse_and_validate(verb, ['--seed', str(int(spec.hi) + 1)] + SHORT[verb])
    assert str(err.value).startswith('--seed must lie in [')
