"""Skydrop ground control station: parcels, deliveries, vehicles, operators and flight history."""

__version__ = "0.1.0"
