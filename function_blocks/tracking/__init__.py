"""Magnet tracking: decide where the cable robot's EE goes from the estimated pose."""
