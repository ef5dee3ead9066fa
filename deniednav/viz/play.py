"""``deniednav play``: drive the robot with the keyboard in a window, seeing what the agent sees.

The window shows the world from above (zones, path, goal, the Lidar rays as observed) beside the camera image as
observed, so a zone switching on is seen the moment the robot drives in. Up arrow: drive (1 m/s); left and right
arrows: turn; R: a new episode; Q or Esc: quit. The simulation runs in simulated time; the viewer waits between
frames so that one control step (``dt``, 0.4 s by default) lasts that long at the default speed. Needs a display
and pygame (``pip install 'deniednav[play]'``).
"""

from __future__ import annotations

import dataclasses
import os
import sys
from typing import Any

import numpy as np

from deniednav.envs.config import EnvConfig

KEYS = "up: drive, left/right: turn, r: new episode, q or esc: quit"
END_FRAMES = 5
"""Frames an episode's outcome stays on screen before the next episode starts."""


class PlayUnavailable(RuntimeError):
    """No window can be opened here: no display, or no pygame."""


def action_from_keys(up: bool, left: bool, right: bool) -> np.ndarray:
    """``[v, w]``: full speed while up is held, else stop; turn left or right at full rate (both: straight)."""
    return np.array([1.0 if up else 0.0, float(left) - float(right)])


def check_display() -> None:
    """A :class:`PlayUnavailable` saying what to do when there is no display to open a window on."""
    if os.environ.get("SDL_VIDEODRIVER"):
        return  # the user chose a driver (``dummy`` for a headless test run)
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise PlayUnavailable(
            "deniednav play needs a window, but there is no display here (neither DISPLAY nor WAYLAND_DISPLAY is "
            "set); run it on a desktop, or write episodes to a GIF with deniednav record"
        )


def _pygame() -> Any:
    try:
        import pygame
    except ImportError as exc:
        raise PlayUnavailable("deniednav play needs pygame: pip install 'deniednav[play]'") from exc
    return pygame


def play(config: EnvConfig, seed: int = 0, speed: float = 1.0, frames: int | None = None) -> int:
    """Open the window and drive until the user quits (or for ``frames`` frames); return the episodes driven."""
    if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not 0 < speed < float("inf"):
        raise ValueError(f"speed must be a number > 0 (simulated time per real time), got {speed!r}")
    from deniednav.envs.vector_env import DeniedNavVectorEnv  # the command line imports this module to parse

    check_display()
    pygame = _pygame()
    env = DeniedNavVectorEnv(1, **dataclasses.asdict(config))
    pygame.init()
    try:
        return _loop(pygame, env, seed, speed, frames)
    finally:
        pygame.quit()
        env.close()


def _loop(pygame: Any, env: Any, seed: int, speed: float, frames: int | None) -> int:
    from deniednav.envs.task import Outcome
    from deniednav.viz.frames import agent_frame

    obs, _ = env.reset(seed=seed)
    path, outcome, episodes, shown, hold = [env.state.poses[0, :2].copy()], Outcome.NONE, 1, 0, 0
    screen, clock = None, pygame.time.Clock()
    while frames is None or shown < frames:
        quit_, restart = _events(pygame)
        if quit_:
            break
        if restart or (outcome != Outcome.NONE and hold >= END_FRAMES):
            obs, _ = env.reset(seed=seed + episodes)
            path, outcome, episodes, hold = [env.state.poses[0, :2].copy()], Outcome.NONE, episodes + 1, 0
        elif outcome == Outcome.NONE:
            pressed = pygame.key.get_pressed()
            action = action_from_keys(pressed[pygame.K_UP], pressed[pygame.K_LEFT], pressed[pygame.K_RIGHT])
            obs, _, terminated, truncated, info = env.step(action[None])
            path.append(env.state.poses[0, :2].copy())
            outcome = Outcome(int(info["outcome"][0])) if terminated[0] or truncated[0] else Outcome.NONE
        else:
            hold += 1
        image = agent_frame(env.frame(0), obs, np.array(path), f"episode {episodes}: {KEYS}", outcome)
        if screen is None:
            screen = pygame.display.set_mode((image.shape[1], image.shape[0]))
            pygame.display.set_caption("deniednav play")
        screen.blit(pygame.surfarray.make_surface(image.swapaxes(0, 1)), (0, 0))
        pygame.display.flip()
        shown += 1
        clock.tick(speed / env.config.dt)  # real time waits here, in the viewer, not in the simulation
    return episodes


def _events(pygame: Any) -> tuple[bool, bool]:
    """``(quit, new episode)`` from the window's events."""
    quit_ = restart = False
    for event in pygame.event.get():
        if event.type == pygame.QUIT or (event.type == pygame.KEYDOWN and event.key in (pygame.K_q, pygame.K_ESCAPE)):
            quit_ = True
        elif event.type == pygame.KEYDOWN and event.key == pygame.K_r:
            restart = True
    return quit_, restart
