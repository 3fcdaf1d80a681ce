"""The ground-station and API links' MAVLink services: routing, telemetry, params, missions, commands."""
