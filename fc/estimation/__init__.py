"""State estimation: the seam the flight logic reads its VehicleState from."""
