# exobench benchmarks: the datasets each suite consists of.
# Variant ids and their distractor kinds: `exobench envs`; kinds: `exobench distractors`.
# `exobench generate --suite NAME` (issue 4) builds every (task, variant, quality) listed here.
version: 1

defaults:
  size: 84            # frame height and width
  action_repeat: 2    # as V-D4RL: 1000 control steps -> 500 agent steps per episode
  profile: fast       # standard = dm_control's visuals (V-D4RL's look), ~10x slower on a CPU
  camera: null        # null: the task's default (quadruped 2, others 0)
  source: embedded    # asset source of the images and videos

suites:
  easy-exo:
    summary: low diversity, no time correlation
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
  tiny:
    summary: a cheap task at a tiny size, for smoke tests and CI
    tasks: [cartpole-swingup]
    variants: [easy-clean, medium-corner, hard-video, hard-grid]
    qualities: [random]
    size: 48
