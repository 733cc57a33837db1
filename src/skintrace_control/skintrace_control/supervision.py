"""Supervision between the temperature measurement and the controller.

A pure state machine (no rclpy, no clock of its own: time comes only from the
sample stamps and from :meth:`Supervisor.tick`). The node calls it with every
sample, before the controller, and asks it what power to send:

1. :meth:`Supervisor.check_sample` classifies one sample, updates the alarms,
   the trip and the mode and says whether the controller may use it
   (``Verdict.use_measurement``) and whether it must first be re-initialised
   from that measurement (``Verdict.reinit``: call
   ``controller.reset(measurement_c, applied_power_w)`` before ``update``);
2. :meth:`Supervisor.tick`, called by a timer with the current sim time,
   detects stale data (a sensor that has gone silent);
3. :meth:`Supervisor.power_override` turns the controller's request into the
   power actually sent in the present mode;
4. :meth:`Supervisor.reset_trip` clears the latched over-temperature trip.

Sample kinds (``Verdict.kind``), checked in this order:

``'duplicate'``
    same stamp as the last accepted sample (a redelivery): the node answers
    with its cached output; no state changes.
``'out_of_order'``
    stamp older than the last accepted sample: ignored, no state changes (it
    does not raise the sensor-failure alarm by itself; a sensor that only
    delivers old samples goes stale, see below).
``'nan'``
    temperature NaN or not a number at all (None, a string, a sequence ...),
    or a stamp that is not a finite number of nanoseconds.
``'inf'``
    temperature +inf or -inf.
``'out_of_range'``
    finite but outside [valid_min_c, valid_max_c] (both bounds are valid),
    including numbers too large for a float.
``'stuck'``
    a valid value, but the flatline check (below) says the sensor is stuck.
``'ok'``
    a valid sample.
``'stale'``
    returned by :meth:`~Supervisor.tick` only.

"Accepted" means the stamp passed the order check, whatever the value: a NaN
sample stamped t makes a second sample stamped t a duplicate.

Sensor failure (the ``sensor_failure`` alarm) is raised at once by a 'nan',
'inf' or 'out_of_range' sample, by stale data and by a *stuck* sensor: a
flatline check (``stuck_samples`` > 0) - the valid value has stayed within
``stuck_band_c`` of the first of the run for at least ``stuck_samples``
consecutive samples while the power sent over the first half of that run
spanned at least ``stuck_power_change_w`` (a heating change whose effect must
have shown by now, for any dead time shorter than half the run; a pipe at
steady state with steady heating is not stuck, however flat; a controller
winding up against a frozen reading is caught once its ramp is that large).
Where the pipe's dead time is known (:attr:`Supervisor.plant_delay_samples`,
set by the supervised loop from the controller's ``delay_samples``), only the
powers of the first half that the dead time has let reach the present sample
count: a healthy noise-free or coarsely quantised transmitter on a pipe with
d >= ``stuck_samples`` / 2 repeats its value for d samples after a step
of the heating, which is no failure (the power sent after sample j shows first
at sample j + 1 + d). And a *noise flatline* check (``expected_noise_c`` > 0): a
reading that repeats (within half the transmitter's ``sensor_resolution_c``) for
:attr:`SupervisionConfig.flatline_samples` samples in a row, a run that healthy
noise of that size gives with probability :data:`FLATLINE_FALSE_ALARM` at most.
That check is off where the noise is below the resolution (a quantised reading
may then sit on one step for ever, healthy). At steady state without noise a
stuck sensor cannot be told from a steady pipe: neither check sees it until the
heating changes. A stuck sensor stays failed until
its value leaves the band (it is repaired); then the recovery count starts. Data is stale when the time
since the last valid sample (or, before any valid sample, since the first
stamp or tick seen) is **more than** ``stale_periods * sample_period_s``:
exactly that long is still fresh. It is detected either by ``tick(now_ns)`` or
by the stamp of the next sample (a valid sample after such a gap raises the
failure and counts as the first good sample of the recovery). The alarm
clears by itself after ``recovery_samples`` consecutive valid samples; a bad
sample or stale data restarts the count; duplicate and out-of-order samples
neither count nor break the run.

Alarm edges (temperatures T of valid samples; ``hyst`` = ``hysteresis_c``):

* low alarm: set when ``T < low``, cleared when ``T >= low + hyst``;
* high alarm: set when ``T > high``, cleared when ``T <= high - hyst``;
* trip: set (latched) when ``T >= trip_c``; :meth:`~Supervisor.reset_trip`
  clears it only when the last valid ``T < trip_c - hyst`` and the sensor has
  not failed.

Alarm limits ``low`` and ``high`` follow the setpoint r when the relative
limits are set (what a heat-trace engineer means by "low alarm 20 K below
setpoint"): ``low = r - low_alarm_below_setpoint_k`` and ``high = r +
high_alarm_above_setpoint_k`` (r from :meth:`Supervisor.set_setpoint`); a
relative limit of None or 0 selects the absolute ``low_alarm_c`` /
``high_alarm_c``. The trip and the plausibility range are always absolute
(the pipe, its coating and the sensor do not care about the setpoint).

So a value exactly at an alarm limit does not raise that alarm, a value
exactly at the limit of the hysteresis band clears it, and a value exactly at
the trip limit trips. Low and high alarms are only evaluated on valid samples
and keep their last value while the sensor has failed.

Modes, in order of precedence:

``'tripped'``
    the trip is latched: 0 W, whatever the sensor does;
``'safe_hold'`` / ``'safe_zero'``
    the sensor has failed (``safe_mode`` 'hold' or 'zero'): the last good
    power, or 0 W;
``'run'``
    the controller's request is sent;
``'init'``
    nothing seen yet: 0 W.

The controller is re-initialised (``Verdict.reinit`` True, exactly once) on
the first sample it is fed after a sensor failure or after a trip, so that it
restarts bumplessly from the measurement; it is not on the very first sample
after 'init' (the controller initialises itself on its first update).

Every edge (sensor failure raised and cleared, each alarm set and cleared,
the trip latched and reset) is also returned once as a :class:`SupervisionEvent`
in ``Verdict.events`` with its cause and value, for a log line that no
throttle may swallow. The trip only latches on a valid, finite measurement,
and the supervisor keeps that value and its cause (:attr:`Supervisor.trip_value_c`,
:attr:`Supervisor.trip_cause`) until the trip is reset.

Stale data found by other means than sim time (a wall-clock watchdog: a cut
link also stops ``/clock``) is reported with :meth:`Supervisor.mark_stale`,
not by faking a tick in the future.

Temperatures in degC, times in s (config) and integer ns (stamps), power in W.
"""

from dataclasses import dataclass, fields
import math
import numbers

from skintrace_infra.numbers import finite_float, require_finite

MODES = ('init', 'run', 'safe_hold', 'safe_zero', 'tripped')
KINDS = ('ok', 'duplicate', 'out_of_order', 'nan', 'inf', 'out_of_range', 'stale', 'stuck')
SAFE_MODES = ('hold', 'zero')


def _count(name, value):
    """``value`` as an int >= 1, or ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ValueError(f'{name} must be an integer >= 1, got {value!r}')
    return int(value)


def _as_stamp(value):
    """A stamp or tick time as int ns, or None when it is not a finite number."""
    if isinstance(value, bool):
        return None
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        try:
            x = float(value)
        except Exception:           # noqa: BLE001 - any object's __float__ may raise anything
            return None
        if math.isfinite(x):
            return int(x)
    return None


def _as_temperature(value):
    """(float, kind): kind None for a finite float, else 'nan', 'inf' or 'out_of_range'."""
    if isinstance(value, (bool, str, bytes)):
        return math.nan, 'nan'
    try:
        x = float(value)
    except OverflowError:           # an int too large for a float
        return math.nan, 'out_of_range'
    except Exception:               # noqa: BLE001 - any object's __float__ may raise anything
        return math.nan, 'nan'
    if math.isnan(x):
        return x, 'nan'
    if math.isinf(x):
        return x, 'inf'
    return x, None


def _fmt_stamp(stamp_ns):
    return f'{stamp_ns / 1e9:.3f} s'


def _show(value):
    """Short text for a rejected input (numbers shown, other objects by type)."""
    if isinstance(value, float) or (isinstance(value, numbers.Integral)
                                    and not isinstance(value, bool)
                                    and abs(value) < 10 ** 30):
        return repr(value)
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return f'<int of {int(value).bit_length()} bits>'
    return f'<{type(value).__name__}>'


def _sane_power(value):
    """A power that may be sent: finite and >= 0, else 0.0 (also for non-numbers)."""
    p = finite_float(value)
    return p if p is not None and p > 0.0 else 0.0


#: Probability that a healthy sensor's noise gives a run of equal readings as long
#: as the noise flatline check's (per run; :func:`flatline_samples`).
FLATLINE_FALSE_ALARM = 1e-9
#: The shortest run of equal readings the noise flatline check ever calls stuck.
FLATLINE_MIN_SAMPLES = 3


def _phi(x):
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


def repeat_probability(noise_c, resolution_c, n):
    """Probability that ``n`` readings of a steady temperature, each with Gaussian
    noise of std ``noise_c`` [K] and rounded to ``resolution_c`` [K], are all equal
    (the worst case over where the temperature lies between two steps).

    0 for ``resolution_c`` 0 and ``n`` >= 2 (continuous readings never repeat
    exactly); 1 without noise.
    """
    s, q, n = float(noise_c), float(resolution_c), int(n)
    if n <= 1 or s <= 0.0:
        return 1.0
    if q <= 0.0:
        return 0.0
    span = int(math.ceil(8.0 * s / q)) + 2
    worst = 0.0
    for i in range(11):                     # offset of the true value from a step
        u = 0.5 * q * i / 10.0
        total = 0.0
        for k in range(-span, span + 1):
            pk = _phi(((k + 0.5) * q - u) / s) - _phi(((k - 0.5) * q - u) / s)
            total += pk ** n
        worst = max(worst, total)
    return worst


def flatline_samples(noise_c, resolution_c, false_alarm=FLATLINE_FALSE_ALARM):
    """The run of equal readings after which a sensor expected to show noise of std
    ``noise_c`` [K] at resolution ``resolution_c`` [K] counts as stuck [samples]:
    the shortest run (at least :data:`FLATLINE_MIN_SAMPLES`) that healthy noise
    gives with probability at most ``false_alarm``; 0 (check off) when
    ``noise_c`` is 0 or below ``resolution_c``, where a healthy quantised reading
    may sit on one step for ever."""
    s, q = float(noise_c), float(resolution_c)
    if not (s > 0.0 and s >= q):
        return 0
    n = FLATLINE_MIN_SAMPLES
    while repeat_probability(s, q, n) > false_alarm:
        n += 1
    return n


@dataclass(frozen=True, kw_only=True)
class SupervisionConfig:
    """Limits and timing of the supervision (keyword-only).

    Parameters
    ----------
    sample_period_s : float > 0
        Sample period h [s].
    valid_min_c, valid_max_c : float
        Range of a plausible measurement [degC]; a sample outside it (the
        bounds themselves are valid) is a sensor failure.
    stale_periods : int >= 1
        Data is stale (a sensor failure) after more than
        ``stale_periods * sample_period_s`` without a valid sample.
    low_alarm_c, high_alarm_c : float
        Self-clearing low and high temperature alarms [degC], absolute; used
        when the matching relative limit below is None or 0.
    low_alarm_below_setpoint_k, high_alarm_above_setpoint_k : float >= 0 or None
        Relative alarm limits [K]: low alarm at ``setpoint - low_alarm_below_setpoint_k``,
        high alarm at ``setpoint + high_alarm_above_setpoint_k``; None or 0:
        the absolute limit applies. The defaults (20 K, 15 K) give the
        absolute defaults (60 C, 95 C) at the paper's setpoint of 80 C; a
        Supervisor that is never told a setpoint uses the absolute limits.
    hysteresis_c : float >= 0
        Band the temperature must come back through to clear an alarm, and
        below ``trip_c`` to reset the trip [K].
    trip_c : float
        Over-temperature trip [degC], latched until :meth:`Supervisor.reset_trip`.
    safe_mode : {'hold', 'zero'}
        Power while the sensor has failed: the last good power, or 0 W.
    recovery_samples : int >= 1
        Consecutive valid samples that clear a sensor failure.
    stuck_samples : int, 0 or >= 2
        Flatline check: consecutive samples within ``stuck_band_c`` [K] of the
        run's first while the power sent over the run's first half spanned at
        least ``stuck_power_change_w`` [W] -> sensor failure ('stuck'); 0: off.
    stuck_band_c : float >= 0
    stuck_power_change_w : float > 0
    expected_noise_c : float >= 0
        Standard deviation of the measurement noise the sensor is expected to show
        [K]; with ``sensor_resolution_c`` it sets the noise flatline check
        (:attr:`flatline_samples`); 0: that check is off.
    sensor_resolution_c : float >= 0
        The transmitter's resolution (quantisation step) [K]; two readings closer
        than half of it count as equal (0: only an exact repeat). The noise
        flatline check is off where ``expected_noise_c`` is below it.

    Raises
    ------
    ValueError
        A field is not a number, not finite, or the limits are not ordered
        ``valid_min_c < low_alarm_c < high_alarm_c < trip_c <= valid_max_c``;
        ``hysteresis_c`` is negative or not smaller than
        ``high_alarm_c - low_alarm_c`` (the low alarm could then still be set
        when the high one sets); a count is not an integer >= 1;
        ``safe_mode`` is unknown.
    """

    sample_period_s: float = 10.0
    valid_min_c: float = -40.0
    valid_max_c: float = 250.0
    stale_periods: int = 3
    low_alarm_c: float = 60.0
    high_alarm_c: float = 95.0
    hysteresis_c: float = 1.0
    trip_c: float = 110.0
    safe_mode: str = 'hold'
    recovery_samples: int = 1
    low_alarm_below_setpoint_k: float = 20.0
    high_alarm_above_setpoint_k: float = 15.0
    stuck_samples: int = 12
    stuck_band_c: float = 0.0
    stuck_power_change_w: float = 1000.0
    expected_noise_c: float = 0.0
    sensor_resolution_c: float = 0.0

    def __post_init__(self):
        h = require_finite('sample_period_s', self.sample_period_s)
        if h <= 0.0:
            raise ValueError(f'sample_period_s must be > 0, got {self.sample_period_s!r}')
        if not (math.isfinite(h * 1e9) and round(h * 1e9) >= 1):
            raise ValueError('sample_period_s must be at least 1 ns and finite in ns, '
                             f'got {self.sample_period_s!r}')
        vmin = require_finite('valid_min_c', self.valid_min_c)
        vmax = require_finite('valid_max_c', self.valid_max_c)
        low = require_finite('low_alarm_c', self.low_alarm_c)
        high = require_finite('high_alarm_c', self.high_alarm_c)
        trip = require_finite('trip_c', self.trip_c)
        hyst = require_finite('hysteresis_c', self.hysteresis_c)
        if not vmin < low:
            raise ValueError(f'low_alarm_c ({low:g}) must be > valid_min_c ({vmin:g})')
        if not low < high:
            raise ValueError(f'high_alarm_c ({high:g}) must be > low_alarm_c ({low:g})')
        if not high < trip:
            raise ValueError(f'trip_c ({trip:g}) must be > high_alarm_c ({high:g})')
        if not trip <= vmax:
            raise ValueError(f'trip_c ({trip:g}) must be <= valid_max_c ({vmax:g}): a trip '
                             'above the valid range could never be seen')
        if hyst < 0.0:
            raise ValueError(f'hysteresis_c must be >= 0, got {self.hysteresis_c!r}')
        if not hyst < high - low:
            raise ValueError(f'hysteresis_c ({hyst:g}) must be < high_alarm_c - low_alarm_c '
                             f'({high - low:g}), else low and high alarms overlap')
        rel = []
        for name in ('low_alarm_below_setpoint_k', 'high_alarm_above_setpoint_k'):
            v = getattr(self, name)
            if v is None:
                rel.append(None)
                continue
            x = require_finite(name, v)
            if x < 0.0:
                raise ValueError(f'{name} must be >= 0 (0: use the absolute limit), got {v!r}')
            rel.append(x or None)
        if rel[0] is not None and rel[1] is not None and not hyst < rel[0] + rel[1]:
            raise ValueError(f'hysteresis_c ({hyst:g}) must be < low_alarm_below_setpoint_k + '
                             f'high_alarm_above_setpoint_k ({rel[0] + rel[1]:g}), else low and '
                             'high alarms overlap')
        _count('stale_periods', self.stale_periods)
        _count('recovery_samples', self.recovery_samples)
        n = self.stuck_samples
        if isinstance(n, bool) or not isinstance(n, int) or n < 0 or n == 1:
            raise ValueError(f'stuck_samples must be 0 (off) or an integer >= 2, got {n!r}')
        if not require_finite('stuck_band_c', self.stuck_band_c) >= 0.0:
            raise ValueError(f'stuck_band_c must be >= 0, got {self.stuck_band_c!r}')
        if not require_finite('stuck_power_change_w', self.stuck_power_change_w) > 0.0:
            raise ValueError(f'stuck_power_change_w must be > 0, got '
                             f'{self.stuck_power_change_w!r}')
        if self.safe_mode not in SAFE_MODES:
            raise ValueError(f'safe_mode must be one of {SAFE_MODES}, got {self.safe_mode!r}')
        for name in ('expected_noise_c', 'sensor_resolution_c'):
            if not require_finite(name, getattr(self, name)) >= 0.0:
                raise ValueError(f'{name} must be >= 0, got {getattr(self, name)!r}')

    @property
    def flatline_samples(self):
        """Consecutive equal readings that make the noise flatline check call the
        sensor stuck (0: the check is off): :func:`flatline_samples` of
        ``expected_noise_c`` and ``sensor_resolution_c``."""
        return flatline_samples(self.expected_noise_c, self.sensor_resolution_c)

    @property
    def sample_period_ns(self):
        """h in integer ns."""
        return int(round(float(self.sample_period_s) * 1e9))

    @property
    def stale_after_ns(self):
        """Longest time without a valid sample that is still fresh [ns]."""
        return int(self.stale_periods) * self.sample_period_ns

    @property
    def trip_reset_below_c(self):
        """The trip may be reset once the temperature is below this [degC]."""
        return float(self.trip_c) - float(self.hysteresis_c)

    def describe(self):
        """Plain dict for logs and reports."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def alarm_limits_c(self, setpoint_c=None):
        """(low, high) alarm limits in force at ``setpoint_c`` [degC].

        A relative limit needs a finite setpoint; without one the absolute
        limit applies.
        """
        low, high = float(self.low_alarm_c), float(self.high_alarm_c)
        r = None
        if setpoint_c is not None:
            try:
                r = float(setpoint_c)
            except (TypeError, ValueError):
                r = None
            if r is not None and not math.isfinite(r):
                r = None
        if r is not None:
            if self.low_alarm_below_setpoint_k:
                low = r - float(self.low_alarm_below_setpoint_k)
            if self.high_alarm_above_setpoint_k:
                high = r + float(self.high_alarm_above_setpoint_k)
        return low, high


@dataclass(frozen=True)
class Alarms:
    """Alarm flags; ``low``, ``high`` and ``sensor_failure`` clear by
    themselves, ``trip`` is latched until :meth:`Supervisor.reset_trip`."""

    low: bool = False
    high: bool = False
    sensor_failure: bool = False
    trip: bool = False


#: Kinds of :class:`SupervisionEvent`.
EVENT_KINDS = ('sensor_failure', 'sensor_recovered', 'low_alarm', 'low_alarm_cleared',
               'high_alarm', 'high_alarm_cleared', 'trip', 'trip_reset')


#: Causes of a sensor failure (``SupervisionEvent.cause``): a bad stamp, a bad value,
#: stale data, a reading that did not follow a heating change (``stuck_model``), a
#: reading that stopped varying where its noise must vary it (``stuck_flatline``).
FAILURE_CAUSES = ('bad_stamp', 'nan', 'inf', 'out_of_range', 'stale', 'stuck_model',
                  'stuck_flatline')


@dataclass(frozen=True)
class SupervisionEvent:
    """One edge of the supervision, to be logged once (never throttled).

    ``kind`` is one of :data:`EVENT_KINDS`; ``message`` a one-line text with
    the cause and the value; ``stamp_ns`` the sample or tick time [ns] (None
    when not known); ``value_c`` the measurement that caused it [degC] (NaN
    for stale data, a bad sample or a reset without a new sample); ``cause``, for a
    sensor failure, one of :data:`FAILURE_CAUSES` ('' for the other kinds).
    """

    kind: str
    message: str
    stamp_ns: int = None
    value_c: float = math.nan
    cause: str = ''


@dataclass(frozen=True)
class Verdict:
    """What the supervisor made of one sample (or one tick).

    ``kind`` is one of :data:`KINDS`. ``use_measurement``: feed the
    measurement to the controller and use its request (True only for a valid
    sample in mode 'run'). ``reinit``: before that, call
    ``controller.reset(measurement_c, applied_power_w)``. ``mode`` and
    ``alarms`` are the state after the sample. ``message`` is '' or a one-line
    reason for the log (set for every rejected sample and on every change of
    an alarm or the mode). ``measurement_c`` is the temperature as a float
    (NaN when not a number; for a tick, NaN).
    """

    kind: str
    use_measurement: bool
    reinit: bool
    mode: str
    alarms: Alarms
    message: str = ''
    measurement_c: float = math.nan
    events: tuple = ()


class Supervisor:
    """Sample checks, alarms, latched trip and safe mode; see the module doc.

    Parameters
    ----------
    config : SupervisionConfig, optional
        Defaults to ``SupervisionConfig()``.
    setpoint_c : float, optional
        Setpoint the relative alarm limits start from [degC] (see
        :meth:`set_setpoint`).
    """

    def __init__(self, config=None, setpoint_c=None):
        if config is None:
            config = SupervisionConfig()
        if not isinstance(config, SupervisionConfig):
            raise ValueError(f'config must be a SupervisionConfig, got {type(config).__name__}')
        self._config = config
        self._low_c, self._high_c = config.alarm_limits_c(setpoint_c)
        self._setpoint_c = setpoint_c
        self._trip_c = float(config.trip_c)
        self._hyst = float(config.hysteresis_c)
        self._vmin = float(config.valid_min_c)
        self._vmax = float(config.valid_max_c)
        self._stale_ns = config.stale_after_ns
        self._safe = 'safe_hold' if config.safe_mode == 'hold' else 'safe_zero'
        self._low = False
        self._high = False
        self._failure = False
        self._trip = False
        self._started = False        # a valid sample or a failure has been seen
        self._stale = False          # tick() found the data stale
        self._good_run = 0           # consecutive valid samples while failed
        self._pending_reinit = False
        self._hold_ok = False        # a 'run' sample since start / the last trip
        self._last_stamp = None      # last accepted stamp [ns]
        self._last_valid_stamp = None
        self._last_valid_c = math.nan
        self._ref_ns = None          # first stamp or tick seen (staleness before any valid sample)
        self._events = []            # SupervisionEvents of the present call
        self._trip_value_c = math.nan
        self._trip_cause = ''
        self._flat_c = None          # first value of the present flat run
        self._flat_powers = []       # power sent after each sample of the run's second half [W]
        self._flat_span = [math.inf, -math.inf]   # min, max power of the run's first half [W]
        self._flat_folded = 0        # samples of the run folded into the span
        self._stuck = False          # flagged stuck; cleared when the value moves
        self._flat_n = config.flatline_samples   # noise flatline check (0: off)
        self._eq_c = 0.5 * float(config.sensor_resolution_c)
        self._still_c = None         # first reading of the present run of equal readings
        self._still_run = 0          # length of that run [samples]
        self._still_stuck = False    # the noise flatline check called the sensor stuck
        self._delay = 0              # the pipe's known dead time [samples] (flatline check)

    # --- state ----------------------------------------------------------------
    @property
    def plant_delay_samples(self):
        """The pipe's dead time d the flatline check allows for [samples] (0: unknown;
        a power change then counts once it lies in the flat run's first half)."""
        return self._delay

    @plant_delay_samples.setter
    def plant_delay_samples(self, value):
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ValueError(f'plant_delay_samples must be an integer >= 0, got {value!r}')
        self._delay = value

    @property
    def config(self):
        """The :class:`SupervisionConfig`."""
        return self._config

    @property
    def mode(self):
        """'init', 'run', 'safe_hold', 'safe_zero' or 'tripped'."""
        if self._trip:
            return 'tripped'
        if self._failure:
            return self._safe
        return 'run' if self._started else 'init'

    @property
    def alarms(self):
        """The present :class:`Alarms`."""
        return Alarms(low=self._low, high=self._high, sensor_failure=self._failure,
                      trip=self._trip)

    @property
    def needs_reinit(self):
        """True while the controller must be re-initialised before it is next fed
        (after a sensor failure or a trip, until a Verdict with ``reinit`` True
        has been returned)."""
        return self._pending_reinit

    @property
    def last_valid_c(self):
        """Temperature of the last valid sample [degC] (NaN before any)."""
        return self._last_valid_c

    @property
    def alarm_limits_c(self):
        """(low, high) alarm limits in force now [degC]."""
        return self._low_c, self._high_c

    @property
    def trip_value_c(self):
        """The valid measurement that latched the present trip [degC]; NaN when none."""
        return self._trip_value_c if self._trip else math.nan

    @property
    def trip_cause(self):
        """Why the present trip latched (one line); '' when none is latched."""
        return self._trip_cause if self._trip else ''

    def set_setpoint(self, setpoint_c):
        """The setpoint the relative alarm limits follow [degC]; never raises.

        The new limits apply from the next valid sample on (an alarm that is
        set clears there if the temperature is inside the new band).
        """
        self._setpoint_c = setpoint_c
        self._low_c, self._high_c = self._config.alarm_limits_c(setpoint_c)

    def set_alarm_limits(self, low_c=None, high_c=None):
        """Alarm limits an operating mode puts in force [degC]; never raises.

        A None (or non-finite) limit takes the one the setpoint gives
        (:meth:`set_setpoint`). Like that, they apply from the next valid sample on.
        """
        low, high = self._config.alarm_limits_c(self._setpoint_c)
        for value, name in ((low_c, 'low'), (high_c, 'high')):
            try:
                v = float(value)
            except (TypeError, ValueError):
                continue
            if math.isfinite(v):
                if name == 'low':
                    low = v
                else:
                    high = v
        self._low_c, self._high_c = low, high

    @property
    def last_valid_stamp_ns(self):
        """Stamp of the last valid sample [ns] (None before any)."""
        return self._last_valid_stamp

    @property
    def stale_after_ns(self):
        """Longest time without a valid sample that is still fresh [ns]."""
        return self._stale_ns

    def is_plausible(self, temperature_c):
        """True for a finite number inside [valid_min_c, valid_max_c] (the range check
        of :meth:`check_sample`, without its side effects)."""
        value, kind = _as_temperature(temperature_c)
        return kind is None and self._vmin <= value <= self._vmax

    # --- samples --------------------------------------------------------------
    def _verdict(self, kind, messages, use=False, reinit=False, value=math.nan):
        events, self._events = tuple(self._events), []
        return Verdict(kind=kind, use_measurement=use, reinit=reinit, mode=self.mode,
                       alarms=self.alarms, message='; '.join(m for m in messages if m),
                       measurement_c=value, events=events)

    def _note(self, messages, kind, text, stamp=None, value=math.nan, cause=''):
        """An edge: a log message and a SupervisionEvent."""
        messages.append(text)
        self._events.append(SupervisionEvent(kind, text, stamp, float(value), cause))

    def _fail(self, text, messages, stamp=None, cause=''):
        """Raise (or keep) the sensor failure; ``text`` goes to the log, ``cause`` (one of
        :data:`FAILURE_CAUSES`) to the event."""
        self._good_run = 0
        self._started = True
        if not self._failure:
            self._failure = True
            self._pending_reinit = True
            what = ('0 W' if self._safe == 'safe_zero' else 'last good power')
            if self._trip:
                what = 'trip stays latched'
            self._note(messages, 'sensor_failure',
                       f'sensor failure ({text}): mode {self.mode}, {what}', stamp, cause=cause)

    def check_sample(self, stamp_ns, temperature_c):
        """Classify one sample and update alarms, trip and mode; never raises.

        Parameters
        ----------
        stamp_ns : int
            Sample stamp [ns of sim time] (a finite float is truncated to int).
        temperature_c : float
            Measured temperature [degC]; anything, including NaN, inf, huge
            numbers and non-numbers.

        Returns
        -------
        Verdict
        """
        messages = []
        stamp = _as_stamp(stamp_ns)
        if stamp is None:
            self._fail('bad stamp', messages, cause='bad_stamp')
            messages.insert(0, f'nan sample: stamp {_show(stamp_ns)} is not a number of ns')
            return self._verdict('nan', messages)
        if self._ref_ns is None:
            self._ref_ns = stamp
        if self._last_stamp is not None and stamp <= self._last_stamp:
            value, _ = _as_temperature(temperature_c)
            if stamp == self._last_stamp:
                return self._verdict('duplicate', [f'duplicate sample at {_fmt_stamp(stamp)}'],
                                     value=value)
            return self._verdict(
                'out_of_order', [f'out-of-order sample at {_fmt_stamp(stamp)} (last '
                                 f'{_fmt_stamp(self._last_stamp)}) ignored'], value=value)
        self._last_stamp = stamp

        value, kind = _as_temperature(temperature_c)
        if kind is None and not self._vmin <= value <= self._vmax:
            kind = 'out_of_range'
        if kind is not None:
            shown = _show(temperature_c) if math.isnan(value) else f'{value:g}'
            reason = {'nan': f'temperature {shown} is not a number',
                      'inf': f'temperature {shown} is infinite',
                      'out_of_range': f'temperature {shown} outside [{self._vmin:g}, '
                                      f'{self._vmax:g}] degC'}[kind]
            messages.append(f'{kind} sample at {_fmt_stamp(stamp)}: {reason}')
            self._fail(f'{kind}: {reason}', messages, stamp, cause=kind)
            return self._verdict(kind, messages, value=value)
        return self._valid_sample(stamp, value, messages)

    def _valid_sample(self, stamp, value, messages):
        ref = self._last_valid_stamp if self._last_valid_stamp is not None else self._ref_ns
        gap = stamp - ref
        if gap > self._stale_ns:
            self._fail(f'stale: no valid sample for {gap / 1e9:g} s', messages, stamp, cause='stale')
        self._last_valid_stamp = stamp
        self._last_valid_c = value
        self._stale = False
        self._started = True
        model_stuck = self._flatline(value, stamp, messages)
        if self._noise_flatline(value, stamp, messages) or model_stuck:
            return self._verdict('stuck', messages, value=value)

        at = _fmt_stamp(stamp)
        if not self._low and value < self._low_c:
            self._low = True
            self._note(messages, 'low_alarm', f'low temperature alarm: {value:g} < '
                       f'{self._low_c:g} degC at {at}', stamp, value)
        elif self._low and value >= self._low_c + self._hyst:
            self._low = False
            self._note(messages, 'low_alarm_cleared', f'low temperature alarm cleared at '
                       f'{value:g} degC (>= {self._low_c + self._hyst:g}) at {at}', stamp, value)
        if not self._high and value > self._high_c:
            self._high = True
            self._note(messages, 'high_alarm', f'high temperature alarm: {value:g} > '
                       f'{self._high_c:g} degC at {at}', stamp, value)
        elif self._high and value <= self._high_c - self._hyst:
            self._high = False
            self._note(messages, 'high_alarm_cleared', f'high temperature alarm cleared at '
                       f'{value:g} degC (<= {self._high_c - self._hyst:g}) at {at}', stamp, value)
        if not self._trip and value >= self._trip_c and math.isfinite(value):
            self._trip = True
            self._pending_reinit = True
            self._hold_ok = False
            self._trip_value_c = value
            self._trip_cause = f'over-temperature {value:g} >= {self._trip_c:g} degC at {at}'
            self._note(messages, 'trip', f'over-temperature TRIP: {value:g} >= {self._trip_c:g} '
                       f'degC at {at}, 0 W until reset', stamp, value)

        if self._failure:
            self._good_run += 1
            if self._good_run >= int(self._config.recovery_samples):
                self._failure = False
                self._good_run = 0
                self._note(messages, 'sensor_recovered',
                           f'sensor recovered at {_fmt_stamp(stamp)} ({value:g} degC): mode '
                           f'{self.mode}', stamp, value)

        use = self.mode == 'run'
        reinit = use and self._pending_reinit
        if use:
            self._pending_reinit = False
            self._hold_ok = True
        return self._verdict('ok', messages, use=use, reinit=reinit, value=value)

    def _flatline(self, value, stamp, messages):
        """The stuck-sensor check (module doc); True while the sensor counts as stuck."""
        cfg = self._config
        n = int(cfg.stuck_samples)
        if n == 0:
            return False
        if self._flat_c is None or abs(value - self._flat_c) > float(cfg.stuck_band_c):
            self._flat_c, self._flat_powers = value, []
            self._flat_span = [math.inf, -math.inf]
            self._flat_folded = 0
            self._stuck = False
            return False
        if self._stuck:
            self._fail('stuck', messages, stamp, cause='stuck_model')   # stays failed
            return True
        run = self._flat_folded + len(self._flat_powers) + 1   # samples, this one included
        # fold the powers of the run's first half into its span (the half only grows), as
        # far as the dead time lets them show at this sample: the power sent after the
        # run's sample j reaches sample j + 1 + d, so the first run - 1 - d of them have
        folded = min(run // 2, run - 1 - self._delay)
        while self._flat_folded < folded and self._flat_powers:
            p = self._flat_powers.pop(0)
            self._flat_folded += 1
            self._flat_span = [min(self._flat_span[0], p), max(self._flat_span[1], p)]
        change = self._flat_span[1] - self._flat_span[0]
        if run >= n and change >= float(cfg.stuck_power_change_w):
            self._stuck = True
            self._fail(f'stuck: {value:g} degC unchanged (band {float(cfg.stuck_band_c):g} K) '
                       f'for {run} samples while the heating over the first half of them '
                       f'changed by {change:g} W', messages, stamp, cause='stuck_model')
            messages.insert(0, f'stuck sample at {_fmt_stamp(stamp)}: {value:g} degC')
            return True
        return False

    def _noise_flatline(self, value, stamp, messages):
        """The noise flatline check (module doc); True while it calls the sensor stuck."""
        n = self._flat_n
        if n == 0:
            return False
        if self._still_c is None or abs(value - self._still_c) > self._eq_c:
            self._still_c, self._still_run, self._still_stuck = value, 1, False
            return False
        self._still_run += 1
        if self._still_stuck:
            self._fail('stuck', messages, stamp, cause='stuck_flatline')
            return True
        if self._still_run >= n:
            self._still_stuck = True
            self._fail(f'stuck: {value:g} degC for {self._still_run} samples, where noise of '
                       f'{float(self._config.expected_noise_c):g} K at a resolution of '
                       f'{float(self._config.sensor_resolution_c):g} K must vary it',
                       messages, stamp, cause='stuck_flatline')
            messages.insert(0, f'stuck sample at {_fmt_stamp(stamp)}: {value:g} degC')
            return True
        return False

    def tick(self, now_ns):
        """Timer check for stale data at sim time ``now_ns`` [ns]; never raises.

        Returns
        -------
        Verdict or None
            A Verdict of kind 'stale' on every tick while the data is stale
            (its ``message`` is set only on the tick that detected it), None
            while the data is fresh or ``now_ns`` is not a number.
        """
        now = _as_stamp(now_ns)
        if now is None:
            return None
        if self._ref_ns is None:
            self._ref_ns = now
            return None
        ref = self._last_valid_stamp if self._last_valid_stamp is not None else self._ref_ns
        gap = now - ref
        if gap <= self._stale_ns:
            return None
        messages = []
        if not self._stale:
            self._stale = True
            messages.append(f'stale data at {_fmt_stamp(now)}: no valid sample for '
                            f'{gap / 1e9:g} s (> {self._stale_ns / 1e9:g} s)')
            self._fail(f'stale: no valid sample for {gap / 1e9:g} s', messages, now, cause='stale')
        return self._verdict('stale', messages)

    def mark_stale(self, cause, now_ns=None):
        """Data went stale by a measure other than sim time; never raises.

        For a wall-clock watchdog (no sample for so many seconds of wall time:
        a cut link also stops ``/clock``, so sim time cannot tell). Raises the
        sensor failure like stale data found by :meth:`tick`; the next valid
        sample counts towards the recovery.

        Parameters
        ----------
        cause : str
            One line for the log and the event, e.g. 'no sample for 10 s of wall time'.
        now_ns : int, optional
            Time the event is filed under [ns] (default: the last stamp seen).

        Returns
        -------
        Verdict
            Kind 'stale'; ``message`` and ``events`` set only when this call
            raised the failure.
        """
        now = _as_stamp(now_ns)
        if now is None:
            now = self._last_stamp if self._last_stamp is not None else self._ref_ns
        why = cause if isinstance(cause, str) and cause.strip() else 'stale data'
        messages = []
        if not self._stale or not self._failure:
            self._stale = True
            self._fail(f'stale: {" ".join(why.split())}', messages, now, cause='stale')
        return self._verdict('stale', messages)

    # --- trip and power -------------------------------------------------------
    def restart_time(self, stamp_ns):
        """The samples' time started over at ``stamp_ns`` (the converter restarted
        behind the loop): the stamp order and the staleness reference begin again
        there; alarms, failure and trip state are kept (a latched trip stays latched)."""
        self._last_stamp = None
        self._last_valid_stamp = None
        self._ref_ns = int(stamp_ns)

    def reset_trip(self, reason=''):
        """Clear the latched trip if it is safe; never raises.

        Accepted when the sensor has not failed and the last valid temperature
        is below ``trip_c - hysteresis_c``. The controller will be
        re-initialised on the next valid sample, and 'hold' has no good power
        to hold until the controller has run again (0 W).

        Parameters
        ----------
        reason : str
            Who/why, for the log.

        Returns
        -------
        (bool, str)
            Success (True also when no trip was latched) and a one-line message.
        """
        why = reason if isinstance(reason, str) else f'<{type(reason).__name__}>'
        why = ' '.join(why.split()) or 'no reason given'
        if not self._trip:
            return True, f'no trip latched ({why})'
        limit = self._config.trip_reset_below_c
        if self._failure:
            return False, ('reset refused: sensor failure, the temperature is unknown '
                           f'(must be below {limit:g} degC)')
        t = self._last_valid_c
        if not t < limit:
            return False, (f'reset refused: temperature {t:g} degC is not below {limit:g} degC '
                           f'(trip_c {self._trip_c:g} - hysteresis_c {self._hyst:g})')
        cause = self._trip_cause
        self._trip = False
        self._pending_reinit = True
        self._hold_ok = False
        text = (f'trip cleared at {t:g} degC ({why}); it had latched on {cause}: mode '
                f'{self.mode}')
        self._events.append(SupervisionEvent('trip_reset', text, self._last_valid_stamp, t))
        return True, text

    def take_events(self):
        """Events filed outside a Verdict (by :meth:`reset_trip`), once each."""
        events, self._events = tuple(self._events), []
        return events

    def power_override(self, requested_power_w, last_good_power_w):
        """The power to send in the present mode; never raises.

        Parameters
        ----------
        requested_power_w : float
            The controller's request [W] (used in 'run').
        last_good_power_w : float
            The last power sent in 'run' [W] (used in 'safe_hold').

        Returns
        -------
        (float, str)
            Power [W], always finite and >= 0 (a NaN, infinite or negative
            input gives 0 W), and the mode that produced it (for
            ``HeatingPower.mode``). 'run': the request; 'safe_hold': the last
            good power, or 0 W when the controller has not run since the start
            or the last trip; 'safe_zero', 'tripped', 'init': 0 W.
        """
        mode = self.mode
        if mode == 'run':
            p = _sane_power(requested_power_w)
        elif mode == 'safe_hold' and self._hold_ok:
            p = _sane_power(last_good_power_w)
        else:
            p = 0.0
        if self._flat_c is not None and int(self._config.stuck_samples) > 0:
            self._flat_powers.append(p)   # the run's second half (the first is folded)
        return p, mode
