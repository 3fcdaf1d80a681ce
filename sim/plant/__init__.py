"""The simulated vehicle: rigid-body dynamics, rotors and motor lag, disturbances, sensors."""
