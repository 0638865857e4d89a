"""Vision landing, what flies: camera model, sources, detection, geolocation, guidance, lander.

==================  ==============================================================
``fisheye``         OCamCalib camera model and mount; the camera frames are named there
``geolocate``       the paper's GeoLocation: marker pixel + attitude + range → NED → lat/lon
``guidance``        PD law ``v = R(ψ)(Kp e + Kd ė)`` and the descent profiles
``filters``         latest fix (the paper) or a Kalman filter over per-frame fixes
``landing``         ``PrecisionLander``: Algorithm 1 with the not-found and lost policies
``landing_stages``  the lander's stages (``LanderStage``), one class each, and their state
``landing_fixes``   a frame's fixes: the lens height, the best detection, the candidates
``landing_frame``   the frame the landing's estimates are in (odometry or the EKF's)
``config``          ``LandingConfig``: every gain, threshold, profile and policy
``pipeline``        frame → detection → landing step; annotated JPEG snapshots
``detectors/``      ``make_detector("ssd" | "classical")``
``sources/``        ``open_source(uri)``: MJPEG/HTTP, RTSP/file, V4L2
``lab/``            what never flies: datasets, training, evaluation, the landing benches
==================  ==============================================================

Nothing here imports ``drone_agent.sim`` or ``lab/`` (``tests/test_import_layers.py``).

"The paper" is the reference paper cited in docs/architecture.md.
"""
