"""The evaluation harness: representation learners, TD3+BC on frozen features, probes.

>>> from exobench.harness import learner_names, register_learner, Learner
"""

from exobench.harness.learners import (
    Learner,
    LearnerSpec,
    learner_names,
    learner_summary,
    learners,
    make_learner,
    register_learner,
)
from exobench.harness.protocols import PROTOCOLS, Protocol, get_protocol

__all__ = [
    "PROTOCOLS",
    "Learner",
    "LearnerSpec",
    "Protocol",
    "get_protocol",
    "learner_names",
    "learner_summary",
    "learners",
    "make_learner",
    "register_learner",
]
