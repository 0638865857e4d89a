"""Vision landing: camera model, detection, geolocation, guidance.

=================  ==============================================================
``fisheye``        OCamCalib camera model and mount; the camera frames are named there
``geolocate``      the paper's GeoLocation: marker pixel + attitude + range → NED → lat/lon
``guidance``       PD law ``v = R(ψ)(Kp e + Kd ė)`` and the descent profiles
``filters``        latest fix (the paper) or a Kalman filter over per-frame fixes
``landing``        ``PrecisionLander``: Algorithm 1 with the not-found and lost policies
``config``         ``LandingConfig``: every gain, threshold, profile and policy
``pipeline``       frame → detection → landing step; annotated JPEG snapshots
``detectors/``     ``make_detector("ssd" | "classical")``
``sources/``       ``open_source(uri)``: MJPEG/HTTP, RTSP/file, V4L2, rendered (PX4 SITL)
``dataset``        rendered, labelled frames; ``train``, ``evaluate``, ``landing_bench``
=================  ==============================================================

"The paper" is the reference paper cited in docs/architecture.md.
"""
