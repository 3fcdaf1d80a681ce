"""The ground station's I/O shells: its MAVLink client and its Zenoh world publisher."""
