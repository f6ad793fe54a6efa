"""Plants: MJCF models plus their coordinate maps (they know nothing of controllers)."""
