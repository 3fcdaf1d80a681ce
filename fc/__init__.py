"""quadsitl flight controller: ST-SMC / NT-ST-SMC cascade, APF avoidance, modes and MAVLink links."""
