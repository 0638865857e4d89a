"""Airspace: zone shapes, route checks against zones and obstacles, routes planned around them."""
