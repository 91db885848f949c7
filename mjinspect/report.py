"""The report dataclasses and their JSON codec, under the name docstrings and users know.

They live in `mjinspect.introspect.report`; this module re-exports them (``from mjinspect.report
import to_jsonable``, ``mjinspect.report.EnvReport``), and nothing else.
"""

from mjinspect.introspect.report import *  # noqa: F403 - the whole public surface, re-exported
from mjinspect.introspect.report import __all__  # noqa: F401
