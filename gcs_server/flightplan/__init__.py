"""Routes as data: validation and flight-time estimate, QGroundControl .plan and GeoJSON exchange.

Pure functions over ``GeoPoint`` lists; no database, no HTTP.
"""
