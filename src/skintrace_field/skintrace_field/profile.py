"""Register profiles of field devices: the schema, declared once, and the loader.

A profile is a YAML file (``config/field/*.yaml``) that says where a frequency
converter and a temperature input module keep what the bridges read and write,
and how the drive is started, stopped and reset. Every key the loader accepts is
one :class:`Key` below (name, type, default, range or choices, unit, what it
means); the loader (:func:`load_profile`, :func:`profile_from_dict`), the
documentation table (:func:`markdown_table`) and the checks are derived from
that one declaration, so no range or choice list is written twice. A bad file is
a :class:`ProfileError` (a ValueError) naming the file, the key and the reason.

Registers (``registers.NAME``): ``address`` (0-based, as on the wire),
``table`` (``holding`` or ``input``), ``type`` (uint16, int16, uint32, int32,
float32), ``word_order`` of the 32-bit types (``big``: most significant word at
the lower address), ``scale`` (register units per engineering unit: per Hz, per
degree C, per W ...) and ``offset`` (the register value at 0 engineering units,
e.g. the 4 mA of a 4-20 mA span), so that ``value = (raw - offset) / scale``.

The contract other tools rely on: a profile has ``registers.frequency_reference``
and ``registers.temperature`` (the first input), each with ``address``,
``table`` and ``scale``.

The independent limiter's registers are optional: ``limiter_temperature`` (its own
input), ``limiter_temperature_status`` and ``limiter_enable`` (its enable lease, a
16-bit holding register only the limiter writes; ``limiter_lease_timeout_s`` is the
drive's supervision of it).

Pure: PyYAML and the parameter schema's checks (skintrace_infra.params), no rclpy.
"""

from dataclasses import dataclass
from functools import cached_property
import math
import os

import yaml

from skintrace_infra.params import ParamSpec

from .codec import type_range

TABLES = ('holding', 'input')
#: register data types and their width in 16-bit words
DTYPES = {'uint16': 1, 'int16': 1, 'uint32': 2, 'int32': 2, 'float32': 2}
WORD_ORDERS = ('big', 'little')

#: Registers the bridges know, and whether a profile must have them.
REGISTER_NAMES = {
    'frequency_reference': ('the frequency reference the bridge writes', True),
    'temperature': ('the first temperature input', True),
    'temperature_2': ('the second temperature input', False),
    'temperature_3': ('the third temperature input', False),
    'temperature_status': ('status bits of the temperature inputs '
                           '(temperature_status.stride bits per input)', False),
    'control_word': ('the drive control word', False),
    'status_word': ('the drive status word', False),
    'actual_frequency': ('the frequency the drive applies', False),
    'output_power': ('the drive output power (its power meter)', False),
    'output_current': ('the drive output current', False),
    'fault_code': ('the active fault code (0: none)', False),
    'earth_leakage': ('the earth-leakage (ground-fault) current', False),
    'keep_alive': ('a register the bridge writes a counter to, so the drive sees the '
                   'master alive (its comm-loss timer)', False),
    'limiter_temperature': ("the independent limiter's own temperature input (a second "
                            'sensor on the pipe, read over the limiter\'s own connection)',
                            False),
    'limiter_temperature_status': ("status bits of the limiter's input (the bits of "
                                   'temperature_status.bits, from bit 0)', False),
    'limiter_enable': ("the limiter's enable lease, a holding register the limiter alone "
                       'writes: a heartbeat that changes every beat, 0 = off; the drive '
                       'coasts when it is 0 or has not changed for limiter_lease_timeout_s',
                       False),
}

#: Names of the control-word bits a profile may give (bit numbers 0..15).
CONTROL_BITS = ('switch_on', 'off2', 'off3', 'run', 'ramp_out_zero', 'ramp_hold', 'ramp_in_zero',
                'fault_reset', 'remote')
#: Names of the status-word bits a profile may give; ``ready``, ``running``, ``fault``
#: are the ones the bridge acts on.
STATUS_BITS = ('ready', 'ready_run', 'running', 'fault', 'off2_inactive', 'off3_inactive',
               'switch_on_inhibited', 'alarm', 'at_setpoint', 'remote', 'comm_loss')
#: Control-word sequences a profile gives (lists of 16-bit words, written in order).
SEQUENCES = ('start', 'stop', 'coast', 'fault_reset')
#: Status bits of one temperature input.
INPUT_STATUS_BITS = ('open_circuit', 'short_circuit', 'out_of_range')


class ProfileError(ValueError):
    """A profile that cannot be used: one line, file, key and reason."""


@dataclass(frozen=True)
class Key:
    """One key of a profile section.

    Parameters
    ----------
    name : str
    kind : {'int', 'float', 'str', 'bool', 'int[]'}
    default : object
        None with ``required`` False: absent means "not given".
    doc : str
    unit : str
    lo, hi : number, optional
        Inclusive range.
    choices : tuple of str
    required : bool
    """

    name: str
    kind: str
    default: object
    doc: str
    unit: str = ''
    lo: object = None
    hi: object = None
    choices: tuple = ()
    required: bool = False

    def check(self, value):
        """Why ``value`` is not acceptable, or None: the parameter schema's own check
        (:meth:`skintrace_infra.params.ParamSpec.check`), and for ``int[]`` a non-empty
        list of 16-bit words."""
        if self.kind == 'int[]':
            if not isinstance(value, list) or not value:
                return f'must be a non-empty list of integers, got {value!r}'
            for v in value:
                if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 0xFFFF:
                    return f'every word must be an integer in [0, 65535], got {v!r}'
            return None
        if self.kind in ('int', 'float') and (isinstance(value, bool)
                                              or not isinstance(value, (int, float))):
            return f'must be a number, got {value!r}'    # a word, a list: not a number at all
        return self._spec.check(value)

    @cached_property
    def _spec(self):
        return ParamSpec(self.name, self.kind, None, self.doc, self.unit, self.lo, self.hi,
                         self.choices)


#: Top-level keys.
TOP_KEYS = (
    Key('name', 'str', None, 'name of the profile', required=True),
    Key('description', 'str', '', 'what device family the profile follows'),
    Key('unit_id', 'int', 1, 'Modbus unit (device) id', '', 0, 255),
    Key('word_order', 'str', 'big', 'default word order of 32-bit registers',
        choices=WORD_ORDERS),
    Key('comm_loss_timeout_s', 'float', 3.0,
        "the drive's own communication-loss timeout: without a write from the master "
        'for this long it stops the heating (a drive setting; the simulated device '
        'applies it)', 's', 0.05, 3600.0),
    Key('comm_loss_action', 'str', 'stop',
        'what the drive does when its comm-loss timer runs out: ramp to 0 Hz and stop '
        "('stop', it starts again on the next start sequence) or trip ('fault', latched "
        'until a fault reset)', choices=('stop', 'fault')),
    Key('limiter_lease_timeout_s', 'float', 2.0,
        "the drive's lease on the limiter's enable: when registers.limiter_enable holds 0, "
        'or has not changed for this long (wall), the drive coasts (output off) until the '
        'heartbeat changes again and a start sequence comes (a drive setting, like '
        'comm_loss_timeout_s; the simulated device applies it)', 's', 0.05, 3600.0),
)
#: Keys of ``registers.NAME``.
REGISTER_KEYS = (
    Key('address', 'int', None, '0-based register address', '', 0, 65535, required=True),
    Key('table', 'str', None, 'register table', choices=TABLES, required=True),
    Key('type', 'str', 'uint16', 'data type', choices=tuple(DTYPES)),
    Key('word_order', 'str', None, 'word order of a 32-bit type (default: the profile\'s)',
        choices=WORD_ORDERS),
    Key('scale', 'float', 1.0, 'register units per engineering unit', '', 1e-9, 1e9),
    Key('offset', 'float', 0.0, 'register value at 0 engineering units (a 4-20 mA span)',
        '', -1e9, 1e9),
    Key('unit', 'str', '', 'engineering unit of the value'),
    Key('min', 'float', None, 'lowest plausible value; below it the reading is out of range',
        '', -1e12, 1e12),
    Key('max', 'float', None, 'highest plausible value; above it the reading is out of range',
        '', -1e12, 1e12),
)
#: Keys of ``reference``: the reference scaling against the drive's own parameter.
REFERENCE_KEYS = (
    Key('full_scale', 'int', None, 'register value that means 100 % of the scaling parameter',
        '', 1, 65535, required=True),
    Key('scaling_hz', 'float', None,
        "the drive's own frequency scaling parameter (the frequency of 100 %)", 'Hz',
        0.1, 100000.0, required=True),
)
#: Keys of ``temperature_status``.
TEMPERATURE_STATUS_KEYS = (
    Key('stride', 'int', 4, 'bits per input in the status register (input i starts at '
        'bit i * stride)', '', 1, 5),
)


def _section(data, keys, where, source):
    if not isinstance(data, dict):
        raise ProfileError(f'{source}: {where} must be a mapping, got {data!r}')
    known = {k.name for k in keys}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ProfileError(f'{source}: {where}: unknown key {unknown[0]!r} '
                           f'(known: {", ".join(sorted(known))})')
    out = {}
    for k in keys:
        if k.name not in data or data[k.name] is None:
            if k.required:
                raise ProfileError(f'{source}: {where}.{k.name} is required ({k.doc})')
            out[k.name] = k.default
            continue
        value = data[k.name]
        if k.kind == 'float' and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        reason = k.check(value)
        if reason:
            raise ProfileError(f'{source}: {where}.{k.name} {reason}')
        out[k.name] = value
    return out


@dataclass(frozen=True)
class Register:
    """One register (or register pair) of a profile; see the module doc."""

    name: str
    address: int
    table: str
    type: str = 'uint16'
    word_order: str = 'big'
    scale: float = 1.0
    offset: float = 0.0
    unit: str = ''
    min: float = None
    max: float = None

    @property
    def words(self):
        """Width in 16-bit registers."""
        return DTYPES[self.type]


def _bits(data, names, where, source, width=16):
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ProfileError(f'{source}: {where} must be a mapping of name: bit, got {data!r}')
    out = {}
    for name, bit in data.items():
        if isinstance(name, bool):
            raise ProfileError(f'{source}: {where}: a key reads as {name!r} (YAML takes '
                               'on/off/yes/no for booleans): quote it or use the names '
                               f'{", ".join(names)}')
        if name not in names:
            raise ProfileError(f'{source}: {where}: unknown bit {name!r} '
                               f'(known: {", ".join(names)})')
        if isinstance(bit, bool) or not isinstance(bit, int) or not 0 <= bit < width:
            raise ProfileError(f'{source}: {where}.{name} must be a bit number in '
                               f'[0, {width - 1}], got {bit!r}')
        out[name] = bit
    return out


@dataclass(frozen=True)
class Profile:
    """A loaded, checked register profile."""

    name: str
    description: str
    unit_id: int
    comm_loss_timeout_s: float
    registers: dict
    comm_loss_action: str = 'stop'          # name -> Register
    limiter_lease_timeout_s: float = 2.0
    reference_full_scale: int = None
    reference_scaling_hz: float = None
    control_bits: dict = None    # name -> bit
    sequences: dict = None       # name -> tuple of words
    status_bits: dict = None     # name -> bit
    input_status_stride: int = 4
    input_status_bits: dict = None
    source: str = ''

    def register(self, name):
        """The register ``name``, or None when the profile has none."""
        return self.registers.get(name)

    def temperature_inputs(self):
        """The temperature registers present, first input first."""
        return [self.registers[n] for n in ('temperature', 'temperature_2', 'temperature_3')
                if n in self.registers]

    def reference_max_hz(self):
        """Highest frequency the reference register can carry [Hz]."""
        reg = self.registers['frequency_reference']
        return (type_range(reg.type)[1] - reg.offset) / reg.scale

    def check_f_max(self, f_max_hz):
        """Raise ProfileError when the drive cannot be asked for ``f_max_hz`` [Hz]
        (the reference register or the drive's scaling parameter ends below it)."""
        if self.reference_scaling_hz is not None and self.reference_scaling_hz < f_max_hz:
            # a reference above 100 % of the scaling parameter is clipped by the drive
            raise ProfileError(
                f'{self.source}: reference.scaling_hz {self.reference_scaling_hz:g} Hz is '
                f'below f_max_hz {f_max_hz:g} Hz: the drive would clip the reference '
                'below the circuit\'s limit (raise the drive\'s scaling parameter)')
        top = self.reference_max_hz()
        if top < f_max_hz:
            raise ProfileError(f'{self.source}: registers.frequency_reference carries at '
                               f'most {top:g} Hz, below f_max_hz {f_max_hz:g} Hz')


def profile_from_dict(data, source='<profile>'):
    """A :class:`Profile` from the parsed YAML mapping (raises ProfileError)."""
    if not isinstance(data, dict):
        raise ProfileError(f'{source}: a profile is a mapping, got {type(data).__name__}')
    sections = {'registers', 'reference', 'control_word', 'status_word', 'temperature_status'}
    top = _section({k: v for k, v in data.items() if k not in sections}, TOP_KEYS, 'profile',
                   source)
    registers = _registers(data.get('registers'), top['word_order'], source)
    full_scale, scaling_hz = _reference(data.get('reference'),
                                        registers['frequency_reference'], source)
    control_bits, seqs = _control_word(data.get('control_word'), registers, source)
    status_bits = _status_word(data.get('status_word'), registers, source)
    stride, input_bits = _temperature_status(data.get('temperature_status'), registers,
                                             source)
    return Profile(name=top['name'], description=top['description'], unit_id=top['unit_id'],
                   comm_loss_timeout_s=top['comm_loss_timeout_s'], registers=registers,
                   comm_loss_action=top['comm_loss_action'],
                   limiter_lease_timeout_s=top['limiter_lease_timeout_s'],
                   reference_full_scale=full_scale, reference_scaling_hz=scaling_hz,
                   control_bits=control_bits, sequences=seqs, status_bits=status_bits,
                   input_status_stride=stride, input_status_bits=input_bits, source=source)


def _registers(regs_in, word_order, source):
    """``registers``: name -> :class:`Register`, the required ones present, no two of one
    table overlapping, the frequency reference a holding register."""
    if not isinstance(regs_in, dict):
        raise ProfileError(f'{source}: registers must be a mapping of name: register')
    registers = {}
    for name, spec in regs_in.items():
        if name not in REGISTER_NAMES:
            raise ProfileError(f'{source}: registers: unknown register {name!r} '
                               f'(known: {", ".join(REGISTER_NAMES)})')
        v = _section(spec, REGISTER_KEYS, f'registers.{name}', source)
        if v['word_order'] is None:
            v['word_order'] = word_order
        if v['min'] is not None and v['max'] is not None and v['min'] > v['max']:
            raise ProfileError(f'{source}: registers.{name}: min {v["min"]:g} > max '
                               f'{v["max"]:g}')
        registers[name] = Register(name=name, **v)
    for name, (doc, required) in REGISTER_NAMES.items():
        if required and name not in registers:
            raise ProfileError(f'{source}: registers.{name} is required ({doc})')
    # no two registers of one table overlap
    spans = {}
    for reg in registers.values():
        for a in range(reg.address, reg.address + reg.words):
            other = spans.setdefault((reg.table, a), reg.name)
            if other != reg.name:
                raise ProfileError(f'{source}: registers.{reg.name} overlaps '
                                   f'registers.{other} at {reg.table} address {a}')
    if any(r.address + r.words > 65536 for r in registers.values()):
        raise ProfileError(f'{source}: a register runs past address 65535')
    if registers['frequency_reference'].table != 'holding':
        raise ProfileError(f'{source}: registers.frequency_reference must be a holding '
                           'register (the bridge writes it)')
    if 'limiter_enable' in registers:
        reg = registers['limiter_enable']
        if reg.table != 'holding' or reg.words != 1:
            raise ProfileError(f'{source}: registers.limiter_enable must be a 16-bit holding '
                               'register (the limiter writes its heartbeat to it)')
        if 'limiter_temperature' not in registers:
            raise ProfileError(f'{source}: registers.limiter_enable needs '
                               "registers.limiter_temperature (the limiter's own input)")
    if 'limiter_temperature_status' in registers and 'limiter_temperature' not in registers:
        raise ProfileError(f'{source}: registers.limiter_temperature_status needs '
                           'registers.limiter_temperature')
    return registers


def _reference(data, ref, source):
    """``reference``: (full_scale, scaling_hz), (None, None) when absent; the scale of the
    reference register ``ref`` must agree with them."""
    if data is None:
        return None, None
    r = _section(data, REFERENCE_KEYS, 'reference', source)
    full_scale, scaling_hz = r['full_scale'], r['scaling_hz']
    want = full_scale / scaling_hz
    if not math.isclose(ref.scale, want, rel_tol=1e-4):
        raise ProfileError(
            f'{source}: registers.frequency_reference.scale {ref.scale:g} disagrees with '
            f'reference.full_scale / reference.scaling_hz = {full_scale} / '
            f'{scaling_hz:g} = {want:g}')
    return full_scale, scaling_hz


def _control_word(cw, registers, source):
    """``control_word``: (bits, sequences); start and stop required with a control_word
    register, a fault reset on a rising edge."""
    cw = cw or {}
    if not isinstance(cw, dict):
        raise ProfileError(f'{source}: control_word must be a mapping (bits, sequences)')
    unknown = sorted(set(cw) - {'bits', 'sequences'})
    if unknown:
        raise ProfileError(f'{source}: control_word: unknown key {unknown[0]!r}')
    control_bits = _bits(cw.get('bits'), CONTROL_BITS, 'control_word.bits', source)
    seq_in = cw.get('sequences') or {}
    if not isinstance(seq_in, dict):
        raise ProfileError(f'{source}: control_word.sequences must be a mapping')
    seq_keys = tuple(Key(n, 'int[]', None, f'control words of {n}') for n in SEQUENCES)
    seqs = {k: tuple(v) for k, v in _section(seq_in, seq_keys, 'control_word.sequences',
                                             source).items() if v is not None}
    if 'control_word' in registers:
        for need in ('start', 'stop'):
            if need not in seqs:
                raise ProfileError(f'{source}: control_word.sequences.{need} is required '
                                   'when the profile has a control_word register')
        if 'fault_reset' in seqs and 'fault_reset' in control_bits:
            bit = 1 << control_bits['fault_reset']
            words = seqs['fault_reset']
            if words[0] & bit or not any(w & bit for w in words):
                raise ProfileError(
                    f'{source}: control_word.sequences.fault_reset must start with the '
                    'fault_reset bit clear and then set it (the drive resets on a rising edge)')
    return control_bits, seqs


def _status_word(sw, registers, source):
    """``status_word``: its bits; ready, running, fault required with a status_word
    register."""
    sw = sw or {}
    if not isinstance(sw, dict) or set(sw) - {'bits'}:
        raise ProfileError(f'{source}: status_word must be a mapping with bits only')
    status_bits = _bits(sw.get('bits'), STATUS_BITS, 'status_word.bits', source)
    if 'status_word' in registers:
        for need in ('ready', 'running', 'fault'):
            if need not in status_bits:
                raise ProfileError(f'{source}: status_word.bits.{need} is required when the '
                                   'profile has a status_word register')
    return status_bits


def _temperature_status(ts, registers, source):
    """``temperature_status``: (stride, bits of one input); the inputs' bits must fit the
    status register."""
    ts = ts or {}
    if not isinstance(ts, dict):
        raise ProfileError(f'{source}: temperature_status must be a mapping')
    stride = _section({k: v for k, v in ts.items() if k != 'bits'}, TEMPERATURE_STATUS_KEYS,
                      'temperature_status', source)['stride']
    input_bits = _bits(ts.get('bits'), INPUT_STATUS_BITS, 'temperature_status.bits', source,
                       width=stride)
    if 'temperature_status' in registers and len(
            [n for n in ('temperature', 'temperature_2', 'temperature_3')
             if n in registers]) * stride > 16 * registers['temperature_status'].words:
        raise ProfileError(f'{source}: temperature_status: {stride} bits per input do not '
                           'fit the status register')
    return stride, input_bits


def profile_dirs():
    """Folders a profile name is looked up in: the checkout's ``config/field`` and the
    installed share of skintrace_field."""
    here = os.path.dirname(os.path.abspath(__file__))
    dirs = []
    # the source checkout (symlink install: this file lives in src/skintrace_field/...)
    top = os.path.realpath(__file__)
    for _ in range(4):   # profile.py -> skintrace_field -> skintrace_field -> src -> top
        top = os.path.dirname(top)
    dirs.append(os.path.join(top, 'config', 'field'))
    try:
        from ament_index_python.packages import get_package_share_directory
        dirs.append(os.path.join(get_package_share_directory('skintrace_field'), 'config',
                                 'field'))
    except Exception:   # noqa: BLE001 - not installed: the checkout only
        pass
    dirs.append(os.path.join(here, 'profiles'))
    return [d for d in dirs if os.path.isdir(d)]


def profile_names():
    """Names of the shipped profiles."""
    names = set()
    for d in profile_dirs():
        names |= {f[:-5] for f in os.listdir(d) if f.endswith('.yaml')}
    return sorted(names)


def resolve_profile(name_or_path):
    """The path of a profile given by path or by shipped name (``generic``, ``abb_drives``)."""
    if os.sep in name_or_path or name_or_path.endswith(('.yaml', '.yml')):
        if not os.path.isfile(name_or_path):
            raise ProfileError(f'{name_or_path}: no such profile file')
        return name_or_path
    for d in profile_dirs():
        path = os.path.join(d, name_or_path + '.yaml')
        if os.path.isfile(path):
            return path
    raise ProfileError(f'unknown profile {name_or_path!r} (shipped: '
                       f'{", ".join(profile_names()) or "none found"}; or give a file path)')


def load_profile(name_or_path):
    """Load and check a profile by shipped name or path (raises ProfileError)."""
    path = resolve_profile(name_or_path)
    try:
        with open(path, encoding='utf-8') as fh:
            data = yaml.safe_load(fh)
    except yaml.YAMLError as exc:
        line = getattr(getattr(exc, 'problem_mark', None), 'line', None)
        where = f' (line {line + 1})' if line is not None else ''
        raise ProfileError(f'{path}: not valid YAML{where}') from None
    except OSError as exc:
        raise ProfileError(f'{path}: {exc.strerror}') from None
    return profile_from_dict(data, path)


def markdown_table(keys):
    """The Markdown table of one section's keys (for docs/field.md)."""
    rows = ['| key | type | default | unit | range / choices | meaning |',
            '| --- | --- | --- | --- | --- | --- |']
    for k in keys:
        default = 'required' if k.required else ('-' if k.default is None else f'`{k.default}`')
        rng = (f'[{k.lo:g}, {k.hi:g}]' if k.lo is not None
               else ', '.join(f'`{c}`' for c in k.choices) or '-')
        rows.append(f'| `{k.name}` | {k.kind} | {default} | {k.unit or "-"} | {rng} | {k.doc} |')
    return '\n'.join(rows)
