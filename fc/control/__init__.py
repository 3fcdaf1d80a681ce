"""The fixed-rate control laws: SMC axes, attitude and position loops, mixer, reference generator."""
