"""The ACRO paper's manipulation gridworlds (appendix "Manipulation Gridworld Environments").

An agent and a block on an ``size x size`` grid (4..8), four actions (0 up, 1 down,
2 left, 3 right), and beside it a second grid of the same size in which an
exogenous object walks at random, whatever the agent does. The paper's text:

* **push**: "the agent moves the block when it moves towards it (moving off the edge
  of the gridworld wraps onto the other side, to prevent the block from getting
  trapped in the corners)". Here the agent and the pushed block both wrap (the grid
  is a torus); the block moves one cell in the action's direction when the agent
  steps onto its cell, so the two never share a cell.
* **pull**: "the agent moves the block along with itself unless it moves to the
  outer edge of the grid, which causes the agent to drop the block". The paper says
  no more, so, choosing the reading that keeps ``(agent, block)`` a Markov state
  with no hidden "holding" flag: the agent *holds* the block while both are on the
  same cell (it picks the block up by stepping onto it); a held block moves with the
  agent to its new cell when that cell is inside the grid, and stays where it was
  (is dropped) when the agent steps onto the outer ring. There is no wrapping in
  pull (the outer edge is what drops the block): a move off the grid leaves the
  agent where it is. Once picked up, the block therefore only ever lies inside.
* **exogenous noise**: the paper gives no details; its probe accuracies on the noise
  (6.24% at 4x4 ... 1.57% at 8x8) are chance over ``size**2`` cells, so the noise is
  one object's cell on a same-sized grid. It moves each step uniformly among
  stay/up/down/left/right with wrapping (the "stay" makes the walk aperiodic: with
  four moves only, on an even torus, its colour parity would flip in lockstep with
  the agent's). It draws from its own generator only, so any action sequence sees the
  same noise trajectory for a given seed.

Observations are RGB uint8 images, ``cell_px`` pixels per cell: the task grid on
the left and the exogenous grid beside it on the right (as the paper's "side"
distractors and its Atari experiments put the noise beside the frame), shape
``(size * cell_px, 2 * size * cell_px, 3)``. The block fills its cell, the agent is
a smaller square inside its cell (so a held block shows around the agent), the
exogenous object fills its cell on a background of another colour.

The dynamics are small pure numpy functions (:func:`push_step`, :func:`pull_step`,
:func:`exo_step`, :func:`render`), vectorised over any leading dimensions, so the
dataset generator runs thousands of episodes at once with the same code.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from exobench.envs.seeding import dataset_rng
from exobench.errors import ConfigError, UnknownNameError

TASKS = ("push", "pull")
SIZES = (4, 5, 6, 7, 8)
MIN_CELL_PX = 3  # the agent's inner square needs a margin of a pixel around it
ACTIONS = ("up", "down", "left", "right")
DELTAS = np.array([[-1, 0], [1, 0], [0, -1], [0, 1]], dtype=np.int64)  # (row, col) per action
EXO_DELTAS = np.array([[0, 0], [-1, 0], [1, 0], [0, -1], [0, 1]], dtype=np.int64)  # stay, then as DELTAS

# Cell labels of a frame, and their colours.
EMPTY, AGENT, BLOCK, AGENT_ON_BLOCK, EXO_EMPTY, EXO = range(6)
COLOURS = {
    "background": (30, 30, 30),
    "agent": (230, 60, 50),
    "block": (50, 110, 230),
    "exo_background": (70, 55, 30),
    "exo": (80, 210, 90),
}


# -- checks ----------------------------------------------------------------------
def check_task(task: str) -> str:
    """``task`` if it is one of :data:`TASKS`, else an :class:`UnknownNameError`."""
    if task not in TASKS:
        raise UnknownNameError("gridworld task", str(task), TASKS)
    return task


def check_size(size: int) -> int:
    """``size`` if it is an int in 4..8 (the paper's sizes), else a :class:`ConfigError`."""
    if isinstance(size, bool) or not isinstance(size, int | np.integer) or int(size) not in SIZES:
        raise ConfigError(f"gridworld size must be an integer from 4 to 8 (the paper's sizes), got {size!r}")
    return int(size)


def check_cell_px(cell_px: int) -> int:
    """``cell_px`` if it is an int of at least :data:`MIN_CELL_PX`, else a :class:`ConfigError`."""
    if isinstance(cell_px, bool) or not isinstance(cell_px, int | np.integer) or cell_px < MIN_CELL_PX:
        raise ConfigError(
            f"cell_px must be an integer >= {MIN_CELL_PX} (the agent is drawn inside its cell "
            f"with a margin), got {cell_px!r}"
        )
    return int(cell_px)


# -- dynamics (pure, vectorised over leading dimensions) -------------------------
def on_edge(pos: np.ndarray, size: int) -> np.ndarray:
    """Whether each ``(..., 2)`` position lies on the outer ring of the grid."""
    pos = np.asarray(pos)
    return np.any((pos == 0) | (pos == size - 1), axis=-1)


def push_step(
    agent: np.ndarray, block: np.ndarray, action: np.ndarray, size: int
) -> tuple[np.ndarray, np.ndarray]:
    """Push: the agent moves (wrapping); stepping onto the block pushes it one cell on (wrapping)."""
    delta = DELTAS[np.asarray(action)]
    new_agent = (np.asarray(agent) + delta) % size
    hit = np.all(new_agent == block, axis=-1, keepdims=True)
    new_block = np.where(hit, (np.asarray(block) + delta) % size, block)
    return new_agent, new_block


def pull_step(
    agent: np.ndarray, block: np.ndarray, action: np.ndarray, size: int
) -> tuple[np.ndarray, np.ndarray]:
    """Pull: the agent moves (walls, no wrap); a held block (same cell) follows unless it reaches the edge."""
    delta = DELTAS[np.asarray(action)]
    new_agent = np.clip(np.asarray(agent) + delta, 0, size - 1)
    held = np.all(np.asarray(agent) == block, axis=-1, keepdims=True)
    inside = ~on_edge(new_agent, size)[..., None]
    new_block = np.where(held & inside, new_agent, block)
    return new_agent, new_block


STEPS: dict[str, Callable[..., tuple[np.ndarray, np.ndarray]]] = {"push": push_step, "pull": pull_step}


def exo_step(exo: np.ndarray, move: np.ndarray, size: int) -> np.ndarray:
    """The exogenous object's step: ``move`` indexes :data:`EXO_DELTAS` (0 stays), wrapping."""
    return (np.asarray(exo) + EXO_DELTAS[np.asarray(move)]) % size


def exo_moves(uniform: np.ndarray) -> np.ndarray:
    """Moves (0..4) from uniform [0, 1) draws.

    Floats, not ``rng.integers``: one ``random()`` per step and one ``random(n)`` for
    a whole episode give the same stream, so the env and the vectorised generator agree.
    """
    return np.minimum((np.asarray(uniform) * len(EXO_DELTAS)).astype(np.int64), len(EXO_DELTAS) - 1)


def cell_of(uniform: np.ndarray, size: int) -> np.ndarray:
    """A uniform cell ``(..., 2)`` from uniform [0, 1) draws."""
    cell = np.minimum((np.asarray(uniform) * size * size).astype(np.int64), size * size - 1)
    return np.stack([cell // size, cell % size], axis=-1)


def initial_state(rng: np.random.Generator, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Agent and block on two different uniform cells (the block is not held at the start)."""
    cells = size * size
    a = int(rng.integers(cells))
    b = (a + 1 + int(rng.integers(cells - 1))) % cells
    return np.array([a // size, a % size]), np.array([b // size, b % size])


def episode_rngs(seed: int) -> dict[str, np.random.Generator]:
    """An episode's generators: ``init`` (agent and block cells) and ``exo`` (the noise, its own)."""
    return {"init": dataset_rng(seed, "gridworld-init"), "exo": dataset_rng(seed, "gridworld-exo")}


# -- rendering -------------------------------------------------------------------
def tiles(cell_px: int) -> np.ndarray:
    """``(6, cell_px, cell_px, 3)`` uint8: the pixels of each cell label."""
    c = {k: np.asarray(v, np.uint8) for k, v in COLOURS.items()}
    out = np.empty((6, cell_px, cell_px, 3), np.uint8)
    out[EMPTY] = c["background"]
    out[BLOCK] = c["block"]
    out[EXO_EMPTY] = c["exo_background"]
    out[EXO] = c["exo"]
    out[AGENT] = c["background"]
    out[AGENT_ON_BLOCK] = c["block"]
    m = max(1, cell_px // 4)
    out[AGENT, m:-m, m:-m] = c["agent"]
    out[AGENT_ON_BLOCK, m:-m, m:-m] = c["agent"]
    return out


def labels(agent: np.ndarray, block: np.ndarray, exo: np.ndarray, size: int) -> np.ndarray:
    """``(..., size, 2 * size)`` cell labels: the task grid, then the exogenous grid."""
    agent, block, exo = np.asarray(agent), np.asarray(block), np.asarray(exo)
    lead = agent.shape[:-1]
    m = int(np.prod(lead, dtype=np.int64))
    rows = np.arange(m)
    task = np.full((m, size * size), EMPTY, np.uint8)
    task[rows, (block[..., 0] * size + block[..., 1]).reshape(m)] = BLOCK
    task[rows, (agent[..., 0] * size + agent[..., 1]).reshape(m)] += AGENT  # AGENT_ON_BLOCK when held
    side = np.full((m, size * size), EXO_EMPTY, np.uint8)
    side[rows, (exo[..., 0] * size + exo[..., 1]).reshape(m)] = EXO
    grid = np.concatenate([task.reshape(m, size, size), side.reshape(m, size, size)], axis=2)
    return grid.reshape(*lead, size, 2 * size)


def render(
    agent: np.ndarray,
    block: np.ndarray,
    exo: np.ndarray,
    size: int,
    cell_px: int,
    tile: np.ndarray | None = None,
) -> np.ndarray:
    """RGB uint8 frames ``(..., size * cell_px, 2 * size * cell_px, 3)`` by indexing a palette of tiles."""
    tile = tiles(cell_px) if tile is None else tile
    grid = labels(agent, block, exo, size)
    lead = grid.shape[:-2]
    pix = tile[grid]  # (..., size, 2 size, px, px, 3)
    n = len(lead)
    pix = pix.transpose(*range(n), n, n + 2, n + 1, n + 3, n + 4)
    return np.ascontiguousarray(pix).reshape(*lead, size * cell_px, 2 * size * cell_px, 3)


# -- environment -----------------------------------------------------------------
class GridworldEnv:
    """One push or pull gridworld with its exogenous walker, Gymnasium-like.

    ``reset(seed)`` returns ``(obs, info)``; ``step(action)`` returns ``(obs, info)``,
    with ``info`` holding ``agent``, ``block``, ``exo`` as ``(row, col)`` tuples, ``t``
    and ``seed``. There is no reward and no end: the dataset generator cuts episodes.
    Episode ``e`` of a dataset made with seed ``s`` is ``reset(seed=episodes/seed[e])``
    followed by its recorded actions.
    """

    n_actions = len(ACTIONS)

    def __init__(self, task: str, size: int, cell_px: int = 4):
        self.task = check_task(task)
        self.size = check_size(size)
        self.cell_px = check_cell_px(cell_px)
        self._step = STEPS[self.task]
        self._tiles = tiles(self.cell_px)
        self.observation_shape = (self.size * self.cell_px, 2 * self.size * self.cell_px, 3)
        self.seed: int | None = None
        self.t = 0
        self._exo_rng: np.random.Generator | None = None

    def reset(self, seed: int | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; ``seed=None`` draws a fresh seed and records it in ``info['seed']``."""
        if seed is None:
            seed = int(np.random.SeedSequence().entropy % (2**31 - 1))
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ConfigError(f"seed must be a non-negative integer, got {seed!r}")
        self.seed = int(seed)
        rngs = episode_rngs(self.seed)
        self.agent, self.block = initial_state(rngs["init"], self.size)
        self._exo_rng = rngs["exo"]
        self.exo = cell_of(self._exo_rng.random(), self.size)
        self.t = 0
        return self.observation(), self.info()

    def step(self, action: int) -> tuple[np.ndarray, dict[str, Any]]:
        """Apply ``action`` (0 up, 1 down, 2 left, 3 right); the noise takes its own step."""
        if self._exo_rng is None:
            raise ConfigError("call reset(seed) before step(action)")
        if isinstance(action, bool) or not isinstance(action, int | np.integer) or not 0 <= action < 4:
            raise ConfigError(f"action must be an integer 0..3 (up, down, left, right), got {action!r}")
        self.agent, self.block = self._step(self.agent, self.block, int(action), self.size)
        self.exo = exo_step(self.exo, exo_moves(self._exo_rng.random()), self.size)
        self.t += 1
        return self.observation(), self.info()

    def observation(self) -> np.ndarray:
        return render(self.agent, self.block, self.exo, self.size, self.cell_px, self._tiles)

    def info(self) -> dict[str, Any]:
        pos = {k: tuple(int(v) for v in getattr(self, k)) for k in ("agent", "block", "exo")}
        return {**pos, "t": self.t, "seed": self.seed}


def make(task: str, size: int, cell_px: int = 4) -> GridworldEnv:
    """A :class:`GridworldEnv` (``task`` push or pull, ``size`` 4..8)."""
    return GridworldEnv(task, size, cell_px)
