"""The fc's I/O shells: the sim client, the Zenoh world subscriber and the control loop."""
