"""Operating modes of the heat-tracing controller, pure: what to hold, what to alarm on.

Heat tracing exists for the hours when the oil stops. The mode maps (mode,
the sensed temperatures, the flow, the maintain setpoint) to the effective
setpoint the controller tracks, the measurement it tracks it on and the alarm
limits in force:

``maintain``
    Today's behaviour: the maintain setpoint; the alarms of the supervision
    (relative to that setpoint) stand.
``shutdown_hold``
    Keep the coldest sensed point at least ``margin_k`` above the protection
    temperature (a wax appearance or hydrate temperature) with the least
    energy: the controller holds ``protection + margin + hold_offset_k`` (the
    offset absorbs the loop's undershoot) and, above it, lets the line cool
    with the heating off. The low alarm is at ``protection + margin`` (a low
    alarm relative to the maintain setpoint would stand through every planned
    hold); the high alarm stays the maintain one.
``preheat``
    Raise the line to ``restart_c`` at no more than ``preheat_rate_k_per_h``:
    the setpoint ramps from the coldest sensed point at the switch; ``ready``
    once the ramp has arrived and the coldest point is within
    ``ready_band_k`` of ``restart_c``.

With several sensors the controller acts on the coldest in every mode (the
heating is one circuit; the coldest point is the one at risk), and the
setpoint is lowered where needed so that the hottest sensed point stays at
most ``hottest_limit_k`` above the maintain (or restart) temperature: on a
line whose loss is uneven the even heating cannot bring every part to the
same temperature.

Switching is bumpless: the controller keeps its state and only the setpoint
moves. In ``shutdown_hold`` and ``preheat`` a setpoint that rises moves up as
a ramp at ``preheat_rate_k_per_h`` from where the line is, one that falls
steps (the heating goes off and the line cools by itself); ``maintain``
takes the setpoint as given (a restart goes through ``preheat`` first).

No-touch time (:func:`no_touch_time_s`): the time until the coldest point
reaches the protection temperature if the flow stopped and the heating went
off now. At zero flow each part of the line is the lumped oil-plus-wall body,
``T - T_sea = (T0 - T_sea) exp(-t / tau)``, so
``t = tau ln((T_cold - T_sea) / (T_prot - T_sea))``.
"""

from dataclasses import dataclass, fields
import math

from skintrace_infra.numbers import require_finite

OPERATING_MODES = ('maintain', 'shutdown_hold', 'preheat')


@dataclass(frozen=True)
class OperatingModeConfig:
    """Parameters of the modes.

    Parameters
    ----------
    protection_c : float
        Protection temperature (wax appearance / hydrate formation) [degC].
    margin_k : float >= 0
        Margin the coldest point keeps above it in ``shutdown_hold`` [K].
    hold_offset_k : float >= 0
        Extra above ``protection + margin`` that the hold regulates to [K].
    restart_c : float or None
        Preheat target [degC]; None: the maintain setpoint.
    preheat_rate_k_per_h : float > 0
        Highest rise rate of the setpoint ramp [K/h].
    ready_band_k : float > 0
        Preheat is ready when the coldest point is within this of restart_c [K].
    hottest_limit_k : float > 0
        With several sensors, the hottest sensed point is held at most this
        above the maintain setpoint (or restart_c, the higher) [K]: on a line
        whose loss is uneven, heating the coldest point further would
        overheat the rest.
    ambient_c : float
        Seawater temperature the line cools to [degC].
    cooldown_time_constant_s : float > 0
        Zero-flow cooling time constant of the line, ``(c_oil + c_wall) / (K pi D)`` [s].
    """

    protection_c: float = 25.0
    margin_k: float = 5.0
    hold_offset_k: float = 1.0
    restart_c: float = None
    preheat_rate_k_per_h: float = 15.0
    ready_band_k: float = 2.0
    hottest_limit_k: float = 10.0
    ambient_c: float = 4.0
    cooldown_time_constant_s: float = 22272.0

    def __post_init__(self):
        for name in ('protection_c', 'margin_k', 'hold_offset_k', 'preheat_rate_k_per_h',
                     'ready_band_k', 'hottest_limit_k', 'ambient_c',
                     'cooldown_time_constant_s'):
            require_finite(name, getattr(self, name))
        for name in ('margin_k', 'hold_offset_k'):
            if getattr(self, name) < 0:
                raise ValueError(f'{name} must be >= 0, got {getattr(self, name)!r}')
        for name in ('preheat_rate_k_per_h', 'ready_band_k', 'cooldown_time_constant_s',
                     'hottest_limit_k'):
            if getattr(self, name) <= 0:
                raise ValueError(f'{name} must be > 0, got {getattr(self, name)!r}')
        if self.protection_c <= self.ambient_c:
            raise ValueError(f'protection_c ({self.protection_c:g}) must be above ambient_c '
                             f'({self.ambient_c:g}): the line cools towards the seawater')

    @property
    def hold_c(self):
        """What ``shutdown_hold`` regulates the coldest point to [degC]."""
        return self.protection_c + self.margin_k + self.hold_offset_k

    @property
    def margin_c(self):
        """``protection + margin`` [degC], the line the coldest point must stay above."""
        return self.protection_c + self.margin_k

    def describe(self):
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class ModeTargets:
    """What the controller does this sample.

    ``setpoint_c`` the effective setpoint [degC], ``control_c`` the measurement
    it is tracked on (the coldest sensed) [degC], ``low_alarm_c`` and
    ``high_alarm_c`` the alarm limits in force (None: the supervision's own,
    relative to the setpoint), ``ready`` (preheat done), ``no_touch_time_s``
    (None: the line is at or below the protection temperature already, or
    never reaches it).
    """

    mode: str
    setpoint_c: float
    control_c: float
    low_alarm_c: float = None
    high_alarm_c: float = None
    ready: bool = False
    no_touch_time_s: float = None


def no_touch_time_s(coldest_c, protection_c, ambient_c, time_constant_s):
    """Time until ``coldest_c`` cools to ``protection_c`` with no heat and no flow [s].

    0 when it is already at or below; None when ``protection_c <= ambient_c``
    (never reached).
    """
    if protection_c <= ambient_c:
        return None
    if coldest_c <= protection_c:
        return 0.0
    return float(time_constant_s) * math.log((coldest_c - ambient_c) / (protection_c - ambient_c))


class OperatingModes:
    """The mode state: the active mode and the setpoint ramp.

    Parameters
    ----------
    config : OperatingModeConfig
    mode : str
        Initial mode.
    high_alarm_above_setpoint_k : float
        The supervision's high alarm distance, kept at the maintain setpoint
        through holds and preheat [K].
    """

    def __init__(self, config=OperatingModeConfig(), mode='maintain',
                 high_alarm_above_setpoint_k=15.0):
        self.config = config
        self.mode = self._check(mode)
        self.high_above_k = float(high_alarm_above_setpoint_k)
        self._ref_c = None          # the setpoint ramp now (None until the first sample)
        self._last_t_s = None
        self.ready = False

    @staticmethod
    def _check(mode):
        if mode not in OPERATING_MODES:
            raise ValueError(f"operating_mode must be one of {', '.join(OPERATING_MODES)}, "
                             f'got {mode!r}')
        return mode

    def set_mode(self, mode):
        """Switch (bumpless: the ramp goes on from where it is); bad names raise, nothing changes."""
        mode = self._check(mode)
        if mode != self.mode:
            self.mode = mode
            self.ready = False
        return self.mode

    def target_c(self, setpoint_c):
        """The mode's final setpoint [degC] for the maintain setpoint ``setpoint_c``."""
        c = self.config
        if self.mode == 'shutdown_hold':
            return c.hold_c
        if self.mode == 'preheat':
            return setpoint_c if c.restart_c is None else c.restart_c
        return setpoint_c

    def update(self, t_s, sensed_c, setpoint_c):
        """The targets for the sample at ``t_s`` [s].

        Parameters
        ----------
        sensed_c : sequence of float
            The sensed temperatures [degC]; non-finite ones are ignored (the
            supervision judges the sample the controller gets).
        setpoint_c : float
            The maintain setpoint [degC].
        """
        c = self.config
        good = [float(x) for x in sensed_c if x is not None and math.isfinite(x)]
        coldest = min(good) if good else math.nan
        hottest = max(good) if good else math.nan
        target = self.target_c(float(setpoint_c))
        dt = 0.0 if self._last_t_s is None else max(0.0, float(t_s) - self._last_t_s)
        self._last_t_s = float(t_s)
        if self.mode == 'maintain' or self._ref_c is None and not good:
            self._ref_c = target            # maintain: the setpoint as given, today's behaviour
        elif self._ref_c is None:
            self._ref_c = min(target, coldest)
        if target <= self._ref_c:
            self._ref_c = target            # falling: step (the line cools by itself)
        else:
            # rising: ramp, from the line's temperature if the ramp is far below it
            start = max(self._ref_c, coldest) if good else self._ref_c
            self._ref_c = min(target, start + c.preheat_rate_k_per_h / 3600.0 * dt)
        if self.mode == 'preheat' and good:
            self.ready = (self._ref_c >= target and coldest >= target - c.ready_band_k)
        out_c = self._ref_c
        if good:
            # the coldest point is tracked, the hottest held below the limit (a min-select:
            # with one sensor the two are the same and the limit never binds)
            limit_c = max(float(setpoint_c), target) + c.hottest_limit_k
            out_c = min(out_c, coldest + (limit_c - hottest))
        low = high = None
        if self.mode != 'maintain':
            low = c.margin_c
            high = float(setpoint_c) + self.high_above_k if self.mode == 'shutdown_hold' \
                else max(float(setpoint_c), target) + self.high_above_k
        ntt = (no_touch_time_s(coldest, c.protection_c, c.ambient_c, c.cooldown_time_constant_s)
               if good else None)
        return ModeTargets(self.mode, float(out_c), coldest, low, high, bool(self.ready), ntt)


#: ControllerState / parameter names of the mode settings (OperatingModeConfig fields)
MODE_PARAMETERS = ('protection_c', 'margin_k', 'hold_offset_k', 'restart_c',
                   'preheat_rate_k_per_h', 'ready_band_k', 'hottest_limit_k')


class ModeHook:
    """The operating modes as the loop uses them, in ``simulate`` and in the node alike.

    Each sample: :meth:`before_sample` gives the loop the mode's setpoint and
    alarm limits and returns the measurement to hand it (the coldest sensed);
    :meth:`fill_state` writes the ControllerState fields, :meth:`diagnostics`
    the /diagnostics values; :meth:`on_flow` takes /pipe/flow.

    Parameters
    ----------
    modes : OperatingModes
    schedule : sequence of (time_s, mode)
        Announced switches (an operating scenario's), applied at the first
        sample with ``t >= time_s``; :meth:`set_mode` switches at any time too.
    """

    def __init__(self, modes, schedule=()):
        self.modes = modes
        self.schedule = sorted((float(t), OperatingModes._check(m)) for t, m in schedule)
        self.targets = None
        self.flow_velocity_m_s = math.nan

    @classmethod
    def from_parameters(cls, values, ambient_c=4.0, cooldown_time_constant_s=22272.0,
                        high_alarm_above_setpoint_k=15.0):
        """From node parameter values (``operating_mode`` and :data:`MODE_PARAMETERS`;
        ``restart_c`` <= -273.15 means the maintain setpoint)."""
        kw = {k: float(values[k]) for k in MODE_PARAMETERS if k in values}
        if kw.get('restart_c') is not None and kw['restart_c'] <= -273.15:
            kw['restart_c'] = None
        cfg = OperatingModeConfig(ambient_c=float(ambient_c),
                                  cooldown_time_constant_s=float(cooldown_time_constant_s), **kw)
        return cls(OperatingModes(cfg, values.get('operating_mode', 'maintain'),
                                  high_alarm_above_setpoint_k))

    @classmethod
    def for_preset(cls, preset_name, values, high_alarm_above_setpoint_k=15.0):
        """From node parameters, with the design preset's seawater and its line's zero-flow
        cooling time constant (the paper's pipe for a preset without a line model).

        A ``scenario`` value (a file path or a name in config/scenarios/) adds the
        scenario's mode switches and its mode settings (over the parameters).
        """
        from skintrace_plant.pipeline import PipelineLine
        from skintrace_plant.presets import get_preset
        pre = get_preset(preset_name)
        line = getattr(pre, 'line', None) or PipelineLine()
        ambient = pre.ambient_c if getattr(pre, 'line', None) is not None else 4.0
        values = dict(values)
        schedule = ()
        if values.get('scenario'):
            from skintrace_plant.flow_profile import read_scenario
            path, data = read_scenario(values['scenario'])
            values.update({k: data[k] for k in MODE_PARAMETERS if data.get(k) is not None})
            try:
                schedule = tuple((float(t), m) for t, m in data.get('operating_modes', ()))
            except (TypeError, ValueError):
                raise ValueError(f'{path}: operating_modes entries are (time_s, mode)') from None
        hook = cls.from_parameters(values, ambient, line.fastest_cooling_time_constant_s,
                                   high_alarm_above_setpoint_k)
        hook.schedule = sorted((float(t), OperatingModes._check(m)) for t, m in schedule)
        return hook

    @property
    def mode(self):
        return self.modes.mode

    def set_mode(self, mode):
        """Switch the mode (bumpless); a bad name raises ValueError and changes nothing."""
        return self.modes.set_mode(mode)

    def on_flow(self, velocity_m_s):
        v = float(velocity_m_s)
        if math.isfinite(v) and v >= 0.0:
            self.flow_velocity_m_s = v

    def before_sample(self, t_s, sensed_c, setpoint_c, loop):
        """Set ``loop``'s setpoint and alarm limits for this sample; the measurement to give it.

        ``sensed_c``: the sensed temperatures (the first is the loop's own
        measurement: a non-finite one is handed on as it is, for the supervision).
        """
        sensed = list(sensed_c)
        while self.schedule and self.schedule[0][0] <= t_s + 1e-9:
            self.modes.set_mode(self.schedule.pop(0)[1])
        tg = self.modes.update(t_s, sensed, setpoint_c)
        self.targets = tg
        loop.setpoint_c = tg.setpoint_c
        loop.supervisor.set_alarm_limits(tg.low_alarm_c, tg.high_alarm_c)
        first = sensed[0] if sensed else math.nan
        if first is None or not math.isfinite(first) or not math.isfinite(tg.control_c):
            return first
        return tg.control_c

    def fill_state(self, st):
        """The ControllerState's operating-mode fields."""
        tg = self.targets
        nan = math.nan
        st.operating_mode = self.modes.mode
        st.effective_setpoint_c = float(tg.setpoint_c) if tg is not None else nan
        st.coldest_c = float(tg.control_c) if tg is not None else nan
        st.no_touch_time_s = (float(tg.no_touch_time_s) if tg is not None
                              and tg.no_touch_time_s is not None else nan)
        st.preheat_ready = bool(tg.ready) if tg is not None else False
        st.flow_velocity_m_s = float(self.flow_velocity_m_s)
        return st

    def diagnostics(self):
        """(key, value) strings for /diagnostics."""
        tg = self.targets
        ntt = None if tg is None else tg.no_touch_time_s
        return [('operating_mode', self.modes.mode),
                ('effective_setpoint_c', 'nan' if tg is None else f'{tg.setpoint_c:.2f}'),
                ('coldest_c', 'nan' if tg is None else f'{tg.control_c:.2f}'),
                ('no_touch_time_s', 'nan' if ntt is None else f'{ntt:.0f}'),
                ('preheat_ready', str(bool(tg is not None and tg.ready)).lower()),
                ('flow_velocity_m_s', f'{self.flow_velocity_m_s:g}')]


__all__ = ['OPERATING_MODES', 'MODE_PARAMETERS', 'OperatingModeConfig', 'ModeTargets',
           'OperatingModes', 'ModeHook', 'no_touch_time_s']
