"""Onboard avoidance: the APF field terms, their compositions, the sidestep and the escape."""
