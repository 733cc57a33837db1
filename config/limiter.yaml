# The independent temperature limiter of the paper circuit (temperature_limiter). Every
# value here is read-only in the running node: a run-time change is refused, so the
# limit can only be changed by editing this file and restarting the limiter.
#
# limit_c lies above the controller's trip_c (110 C in paper.yaml's supervision), so the
# controller trips first and the limiter is the independent back-up.
# Ground-fault levels are set at commissioning above the circuit's normal leakage; 30 mA
# is the usual equipment-protection trip level for heat-tracing circuits (docs/safety.md).
#
# credential_hash: the salted scrypt hash of the reset credential. The example's
# credential is "change-me": replace it at commissioning with the hash of your own
#   echo 'your credential' | python -m skintrace_protection.credential
# reset_lockout_*: every reset_lockout_attempts wrong credentials in a row lock the reset out
# for reset_lockout_s of wall time, twice as long at each further lockout, at most
# reset_lockout_max_s; the right credential outside a lockout clears the count.
# state_file (not set here): a file that keeps the latch across a restart of the limiter
# process, so that a limiter killed while armed comes back tripped (cause 'restart').
temperature_limiter:
  ros__parameters:
    limit_c: 120.0
    hysteresis_k: 10.0
    valid_min_c: -40.0
    valid_max_c: 400.0
    open_circuit_c: 850.0
    stale_timeout_s: 5.0
    ground_fault_alarm_ma: 20.0
    ground_fault_trip_ma: 30.0
    test_leakage_ma: 45.0
    current_off_alarm_a: 0.5
    min_current_a: 1.0
    resistance_drift_pct: 10.0
    credential_hash: "scrypt$16384$8$1$5c1e7a11c0de5a1700112233445566ff$b4081cbbbe1d6d5f1f18ac7ede05c6c9e542402aa18603b7b5c2e28089a6b457"
    reset_lockout_attempts: 3
    reset_lockout_s: 30.0
    reset_lockout_max_s: 900.0
