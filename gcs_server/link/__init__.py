"""The GCS end of the agent link: sessions, command dispatch, presence.

``session`` speaks the protocol with one connected agent; ``registry`` knows
which vehicles this process holds and routes to them over the hub;
``dispatcher`` sends commands and assignments; ``presence`` turns telemetry
(or its absence) into online/stale/offline; ``stats`` measures link health.
"""
