"""Dispatch: which available vehicle flies which queued parcel (``planner``), pure and fast."""
