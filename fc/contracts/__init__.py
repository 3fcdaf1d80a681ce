"""What crosses a process boundary (interfaces.md): typed messages, codecs, frames, the mission file."""
