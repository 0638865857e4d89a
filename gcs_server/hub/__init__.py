"""Publish/subscribe between the parts of the GCS, in one process or across several.

One interface (``base.Hub``) with two implementations: ``inprocess.InProcessHub``
(the embedded default) and ``redis.RedisHub`` (several GCS processes share one
Redis). ``topics`` names what travels over it.
"""
