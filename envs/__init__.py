"""The paper's worlds, registered with Gymnasium when ``smile_sb3`` is imported."""

from gymnasium.envs.registration import register, registry

from smile_sb3.envs import maps
from smile_sb3.envs.four_room import FOUR_ROOM_10X10, FOUR_ROOM_13X13, NINE_ROOM_22X22, FourRoomEnv
from smile_sb3.envs.playworld import PlayworldEnv

__all__ = [
    "FOUR_ROOM_10X10",
    "FOUR_ROOM_13X13",
    "NINE_ROOM_22X22",
    "FourRoomEnv",
    "PlayworldEnv",
    "maps",
    "register_envs",
]


def register_envs() -> None:
    """Register the FourRoom-v0, FourRoom10x10-v0 and Playworld-v0 ids (idempotent)."""
    specs = {
        "smile_sb3/FourRoom-v0": ("smile_sb3.envs.four_room:FourRoomEnv", {}, 1000),
        "smile_sb3/FourRoom10x10-v0": (
            "smile_sb3.envs.four_room:FourRoomEnv",
            {"map": "10x10"},
            1000,
        ),
        "smile_sb3/Playworld-v0": ("smile_sb3.envs.playworld:PlayworldEnv", {}, 500),
    }
    for env_id, (entry, kwargs, steps) in specs.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry, kwargs=kwargs, max_episode_steps=steps)


register_envs()
