"""Field I/O over Modbus TCP: register profiles, drive and input-module logic, bridges."""
