"""A lab's cohort, for the cohort workflow: its sample sheets (:mod:`.sheets`), its summaries (:mod:`.summary`), and the example cohort (:mod:`.example`)."""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
