"""The vehicle on the wire: PX4's MAVLink endpoint (ports, streams, protocols) over UDP."""
