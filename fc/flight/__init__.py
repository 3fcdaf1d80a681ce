"""Flight logic: the FlightController step, modes, commands, tasks, failsafes, land detector, missions."""
