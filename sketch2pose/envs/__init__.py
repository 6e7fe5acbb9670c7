"""Environments: MatchSketchEnv (move one part until its drawing matches the goal sketch), its
settings, tasks and actions. Importing this package registers the gymnasium ids."""

import gymnasium as gym

ENV_IDS = {
    "sketch2pose/MatchSketch-v0": {},
    "sketch2pose/MatchSketchDiscrete-v0": {"action_type": "discrete"},
}
for _id, _kwargs in ENV_IDS.items():
    if _id not in gym.registry:
        gym.register(_id, entry_point="sketch2pose.envs.match_sketch:MatchSketchEnv", kwargs=_kwargs)
