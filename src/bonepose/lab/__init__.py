"""A lab's trial, files in and files out: what ``bonepose reconstruct``, the cohort's jobs and the real-data stage run.

- :mod:`.pipeline`: calibrate, reconstruct, write (:func:`reconstruct_files`, :func:`calibrate_files`, :func:`record_files`);
- :mod:`.calibrate`: the functional calibration (SCoRE and SARA on a moving trial, then the static again);
- :mod:`.sidejob`: the figure and the recording written by child processes beside the solve.
"""

from bonepose._shared.lazy import attach_stub

__getattr__, __dir__, __all__ = attach_stub(__name__, __file__)
