"""quadsitl flight controller: ST-SMC / NT-ST-SMC cascade, APF avoidance, modes and MAVLink links."""

from fc.platform import accel

accel.install_switch()  # before any compiled core is imported (fc.platform.accel)
