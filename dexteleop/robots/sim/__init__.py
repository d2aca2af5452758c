"""robots/sim."""
