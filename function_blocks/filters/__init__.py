"""Digital filters as function blocks (low-pass on the Hall channels)."""
