# exobench benchmarks: the datasets each suite consists of.
# Variant ids and their distractor kinds: `exobench envs`; kinds: `exobench distractors`.
# `exobench generate --suite NAME [--preset tiny|small|paper]` builds every (task, variant, quality) listed.
version: 1

defaults:
  size: 84                  # frame height and width
  action_repeat: 2          # as V-D4RL: 1000 control steps -> 500 agent steps per episode
  profile: fast             # standard = dm_control's visuals (V-D4RL's look), ~10x slower on a CPU
  source: embedded          # asset source of the images and videos (see `exobench assets list`)
  steps_per_quality: 100000 # as V-D4RL: 100k transitions per quality, twice that for medium-expert
  seed: 0
  release: v0               # release ids: exobench/<task>-<variant>-<quality>-<release>

suites:
  easy-exo:
    summary: "low diversity, no time correlation; shift-* are V-D4RL's distracting datasets"
    tasks: [cheetah-run, walker-walk, humanoid-walk]
    variants: [easy-clean, easy-image, shift-easy, shift-medium, shift-hard]
    qualities: [random, medium-replay, medium, medium-expert, expert]
  medium-exo:
    summary: low diversity or simple time correlation
    tasks: [cheetah-run, walker-walk, humanoid-walk]
    variants: [medium-corner, medium-side, medium-video]
    qualities: [random, medium-replay, medium, medium-expert, expert]
  hard-exo:
    summary: high diversity and rich time correlation
    tasks: [cheetah-run, walker-walk, humanoid-walk]
    variants: [hard-image, hard-video, hard-grid]
    qualities: [random, medium-replay, medium, medium-expert, expert]
  smoke:
    summary: a cheap task in every suite's hardest variants, for a first run and CI
    tasks: [cartpole-swingup]
    variants: [easy-clean, medium-corner, hard-video, hard-grid]
    qualities: [random, expert]

presets:
  tiny:     # a few minutes on 2 cores: the README's first command
    episodes: 2
    size: 48
  small:
    episodes: 20
  paper: {}   # the sizes above: 200 episodes per quality (400 for medium-expert), 84x84

# The ACRO paper's manipulation gridworld probes (appendix): `exobench gridworld --suite NAME`.
gridworlds:
  acro-manipulation:
    summary: "push/pull gridworlds with an exogenous walker beside the grid; random policy; probe accuracy of agent, block, exogenous cell"
    tasks: [push, pull]
    sizes: [4, 8]
    samples: 500000
    methods: [acro, inverse-1step, bc, autoencoder, ac-state, random]
  smoke:
    summary: "one small gridworld, for a first run and CI"
    tasks: [push]
    sizes: [4]
    samples: 20000
    methods: [acro, random]
