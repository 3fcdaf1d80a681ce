"""The sim's I/O shells: PX4's simulator API server and the referee's Zenoh link."""
