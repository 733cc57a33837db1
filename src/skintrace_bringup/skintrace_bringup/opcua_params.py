"""Parameters of ``opcua_gateway``, declared once (pure, no rclpy)."""

from skintrace_infra.params import NodeSchema, ParamSpec

OPCUA_GATEWAY = NodeSchema('opcua_gateway', 'opcua_gateway', (
    ParamSpec('host', 'str', '127.0.0.1',
              'Address the OPC UA server binds to and names in its endpoint (loopback by '
              'default)', read_only=True),
    ParamSpec('port', 'int', 4840, 'OPC UA TCP port (0: any free port, logged at start)',
              'port', 0, 65535, read_only=True),
    ParamSpec('circuits', 'str[]', None,
              'Namespaces of the circuits served (each one object under Objects/Circuits)',
              read_only=True, default_doc="the node's own namespace"),
    ParamSpec('users_file', 'str', '',
              'Users and roles (./skintrace opcua user add); required unless '
              'allow_anonymous', read_only=True),
    ParamSpec('pki_dir', 'str', 'opcua_pki',
              'PKI folder: own/ (the server certificate, made at first start), '
              'trusted/certs/, rejected/certs/', read_only=True),
    ParamSpec('allow_anonymous', 'bool', False,
              'Lab only: also offer security None and anonymous login (warned at start)',
              read_only=True),
    ParamSpec('temperature_range_c', 'float[]', [-20.0, 200.0],
              'EURange of Temperature and Setpoint (the setpoint parameter\'s range)', 'degC',
              read_only=True),
    ParamSpec('power_range_w', 'float[]', [0.0, 300000.0], 'EURange of HeatingPower', 'W',
              read_only=True),
    ParamSpec('frequency_range_hz', 'float[]', [0.0, 1000.0], 'EURange of Frequency', 'Hz',
              read_only=True),
    ParamSpec('login_delay_s', 'float', 0.25,
              'Refusal window after the first failed login of a user name; doubled with '
              'each further failure in a row', 's', 0.0, 60.0, read_only=True),
    ParamSpec('request_timeout_s', 'float', 3.0,
              "Deadline of a write through the controller's parameter service or a "
              'ResetTrip call', 's', 0.1, 60.0, read_only=True),
), summary='OPC UA server for the plant\'s DCS (asyncua): every circuit\'s temperature, '
           'setpoint, power, frequency, mode, alarms and trip; Setpoint writable and '
           'ResetTrip callable by operators; SignAndEncrypt and user names by default.')
