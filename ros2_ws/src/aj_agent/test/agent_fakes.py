"""Small stand-ins for aj_sim's Observation and StepInfo (duck-typed by the agent cores)."""

from dataclasses import dataclass, field
from typing import List, Tuple


@dataclass(frozen=True)
class Obs:
    """Like aj_vocab.records.Observation."""

    ranges: Tuple[float, float, float, float] = (5.0, 5.0, 5.0, 5.0)  # up, right, down, left
    velocity: Tuple[float, float] = (0.0, 0.0)
    battery: float = 100.0
    recharge: Tuple[float, float] = (3.0, 4.0)


@dataclass(frozen=True)
class Step:
    """Like aj_vocab.records.StepInfo."""

    tick: int = 0
    episode: int = 0
    command: int = 255
    reward: float = 0.0
    collision: bool = False
    collisions: int = 0
    impact_speed: float = float('nan')
    impact_speeds: List[float] = field(default_factory=list)
    goal_reached: bool = False
    battery_depleted: bool = False
    battery: float = 100.0
    recharging: bool = False
    done: bool = False
    truncated: bool = False


class BoxEnv:
    """A tiny stand-in env: a point mass in an empty box, goal in the lower right corner.

    One tick: velocity += 0.595 m/s along the command (clipped to 3 m/s), position integrated,
    walls bounce (restitution 0.5, reward -10), goal region (reward 0, done), -1 otherwise,
    step cap ``max_steps`` (truncated). Battery drains 1 % per tick down to 10 % (depleted,
    reward -10) and recharges 10 % per tick within 1 m of the recharge point.
    """

    def __init__(self, size=8.0, max_steps=300, battery=False):
        self.size, self.max_steps, self.battery_on = size, max_steps, battery
        self.recharge_point = (1.0, size - 1.0)
        self.episode = -1

    def _obs(self):
        x, y = self.pos
        s = self.size
        return Obs((s - y, s - x, y, x), tuple(self.vel), self.battery,
                   (self.recharge_point[0] - x, self.recharge_point[1] - y))

    def reset(self):
        self.episode += 1
        self.tick = 0
        self.pos = [1.0, self.size - 1.5]
        self.vel = [0.0, 0.0]
        self.battery = 100.0
        return self._obs(), Step(0, self.episode, battery=self.battery)

    def step(self, command):
        dv = 0.25 / 0.42
        ax, ay = ((0, 1), (1, 0), (0, -1), (-1, 0))[command]
        self.vel = [max(-3.0, min(3.0, self.vel[0] + ax * dv)),
                    max(-3.0, min(3.0, self.vel[1] + ay * dv))]
        collisions = 0
        for i in (0, 1):
            self.pos[i] += self.vel[i]
            if self.pos[i] < 0.0 or self.pos[i] > self.size:
                self.pos[i] = min(self.size, max(0.0, self.pos[i]))
                self.vel[i] *= -0.5
                collisions += 1
        self.tick += 1
        depleted = False
        if self.battery_on:
            x, y = self.pos
            near = (x - self.recharge_point[0]) ** 2 + (y - self.recharge_point[1]) ** 2 < 1.0
            self.battery = min(100.0, self.battery + 10.0) if near else self.battery - 1.0
            if self.battery <= 10.0:
                self.battery, depleted = 10.0, True
        goal = self.pos[0] > self.size - 1.5 and self.pos[1] < 1.5
        reward = 0.0 if goal else (-10.0 if collisions or depleted else -1.0)
        truncated = not goal and self.tick >= self.max_steps
        step = Step(self.tick, self.episode, command, reward, collisions > 0, collisions,
                    goal_reached=goal, battery_depleted=depleted, battery=self.battery,
                    done=goal or truncated, truncated=truncated)
        return self._obs(), step


def run_episodes(controller, env, episodes):
    """Drive a controller through whole episodes; return per-episode (steps, collisions)."""
    results = []
    for _ in range(episodes):
        obs, step = env.reset()
        collisions = 0
        while True:
            if step.done:  # as aj_bringup.batch does
                controller.end_episode(step.tick, step.episode, obs, step)
                break
            command, _ = controller.act(step.tick, step.episode, obs, step)
            obs, step = env.step(command)
            collisions += step.collisions
        results.append((step.tick, collisions))
    return results
