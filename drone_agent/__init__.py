"""Skydrop's mission computer: agent link, mission, MAVSDK flight and vision landing."""
