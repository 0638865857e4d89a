"""PX4's flight logic, imitated: commander (arming, modes, failsafes), navigator, parameters."""
