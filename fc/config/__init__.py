"""The fc's typed configuration tree and its PX4-style MAVLink parameters."""
