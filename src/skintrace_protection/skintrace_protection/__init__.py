"""skintrace_protection: protection of a heating circuit that does not depend on the controller.

Pure modules (no rclpy): ``limiter`` (the latched temperature limiter, its
sensor checks, ground-fault supervision and heater health joined into one
decision per sample), ``credential`` (the salted hash a reset is checked
against), ``ground_fault``, ``heater_health``, ``limiter_config`` (the
limiter's configuration file), ``enable_output`` (where the enable goes) and
``field_io`` (its own Modbus TCP connection in the field). The ROS node
``limiter_node`` is a thin shell. This package imports only ``skintrace_infra``,
``skintrace_msgs`` and ``skintrace_field`` (the one Modbus client, codec and
profiles) of the project: never the controller, never the plant.
"""

__version__ = '0.1.0'
