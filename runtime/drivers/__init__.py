"""Fieldbus drivers behind one abstract interface, picked by name from the project."""
