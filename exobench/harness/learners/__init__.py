"""The registered representation learners (import registers them)."""

from exobench.harness.learners import contrastive, fixed, inverse, reconstruction
from exobench.harness.learners.base import (
    Learner,
    LearnerSpec,
    learner_names,
    learner_summary,
    learners,
    make_learner,
    register_learner,
)

__all__ = [
    "Learner",
    "LearnerSpec",
    "contrastive",
    "fixed",
    "inverse",
    "learner_names",
    "learner_summary",
    "learners",
    "make_learner",
    "reconstruction",
    "register_learner",
]
