"""Run-time parameter changes of ``pipe_plant`` applied to its pure parts (no rclpy).

:func:`apply_changes` sets what the stepper, the converter and the simulator hold
and tells the node what is left for it to do (its timer, its start, a log line).
"""

#: parameter -> (object key, attribute, type) set directly on the pure parts
_DIRECT = {
    'command_watchdog_periods': ('stepper', 'command_watchdog_periods', float),
    'command_timeout_s': ('stepper', 'command_timeout_s', float),
    'republish_period_s': ('stepper', 'republish_period_s', float),
    'leakage_ma': ('converter', 'leakage_ma', float),
    'ground_fault_ma': ('converter', 'ground_fault_ma', float),
    'stuck_current_a': ('converter', 'stuck_current_a', float),
    'enable_wait_s': ('converter', 'enable_wait_s', float),
}


def apply_changes(changes, stepper, converter, sim):
    """Apply ``changes`` (name -> validated value); returns the node's remaining work:
    a set of 'start' (unpaused: publish sample 0 if not yet), 'paused' (log it) and
    'retime' (the real-time factor changed)."""
    parts = {'stepper': stepper, 'converter': converter}
    todo = set()
    for name, value in changes.items():
        if name in _DIRECT:
            key, attr, kind = _DIRECT[name]
            setattr(parts[key], attr, kind(value))
        elif name in converter.switches:
            converter.switches[name] = bool(value)
        elif name == 'flow_velocity_m_s':
            sim.set_flow_velocity(value)
        elif name == 'paused':
            stepper.set_paused(bool(value))
            todo.add('paused' if value else 'start')
        elif name == 'real_time_factor':
            todo.add('retime')
    return todo


__all__ = ['apply_changes']
