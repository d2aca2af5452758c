"""robots/models."""
