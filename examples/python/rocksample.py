"""RockSample(7, 8) of Smith and Simmons (2004) in Python, on the standard layout, drawing as the C++
`rocksample` plugin draws: the same seeds give the same trials, so the two can be timed at equal queries."""
import math

import aippms

NORTH, SOUTH, EAST, WEST, SAMPLE, FIRST_CHECK = range(6)
ROCKS_7_8 = [(2, 0), (0, 1), (3, 1), (6, 3), (2, 4), (3, 4), (5, 5), (1, 6)]


class RockSample(aippms.Problem):
    """RockSample(n, k): sample the good rocks, check them from afar with a noisy sensor, exit east. A sampled
    rock is retired: neither sampled nor checked again."""
    name = "python_rocksample"
    discount = 0.95
    max_steps = 200

    def __init__(self, size=7, rocks=ROCKS_7_8, half_efficiency_distance=20.0):
        self.size, self.rocks = size, list(rocks)
        self.rock_at = {cell: i for i, cell in enumerate(self.rocks)}
        self.action_names = ["north", "south", "east", "west", "sample"] + [
            f"check_{i + 1}" for i in range(len(self.rocks))]
        self.suggested_settings = {"max_depth": max(30, 2 * (size + len(self.rocks))), "rollout": "random",
                                   "exploration": 20.0}
        # check accuracy per (cell, rock), as the C++ plugin computes it: 0.5 (1 + 2^(-d / d0))
        self.accuracy = {(x, y, i): 0.5 * (1.0 + 2.0 ** (-math.hypot(rx - x, ry - y) / half_efficiency_distance))
                         for x in range(size) for y in range(size) for i, (rx, ry) in enumerate(self.rocks)}

    # A state: (x, y, good: a bit mask, exited, sampled: a bit mask of the retired rocks)
    def initial_state(self, rng):
        good = 0
        for i in range(len(self.rocks)):
            if rng.bernoulli(0.5):
                good |= 1 << i
        return (0, self.size // 2, good, False, 0)

    def is_terminal(self, state):
        return state[3]

    def actions(self, state):
        x, y, _, exited, sampled = state
        if exited:
            return []
        moves = [a for a, ok in ((NORTH, y + 1 < self.size), (SOUTH, y > 0), (EAST, True), (WEST, x > 0)) if ok]
        if (x, y) in self.rock_at and not sampled >> self.rock_at[(x, y)] & 1:
            moves.append(SAMPLE)
        return moves + [FIRST_CHECK + i for i in range(len(self.rocks)) if not sampled >> i & 1]

    def step(self, state, action, rng):
        x, y, good, exited, sampled = state
        if action >= FIRST_CHECK:
            rock = action - FIRST_CHECK
            right = rng.bernoulli(self.accuracy[(x, y, rock)])
            return state, 0.0, "good" if right == bool(good >> rock & 1) else "bad"
        if action == SAMPLE:
            rock = self.rock_at[(x, y)]
            retired = sampled | 1 << rock
            if not good >> rock & 1:
                return (x, y, good, exited, retired), -10.0, "none"
            return (x, y, good & ~(1 << rock), exited, retired), 10.0, "none"
        if action == EAST and x == self.size - 1:
            return (x, y, good, True, sampled), 10.0, "none"
        dx, dy = {NORTH: (0, 1), SOUTH: (0, -1), EAST: (1, 0), WEST: (-1, 0)}[action]
        return (x + dx, y + dy, good, exited, sampled), 0.0, "none"

    def observation_likelihood(self, state, action, next_state, observation):
        if action < FIRST_CHECK:
            return 1.0 if observation == "none" else 0.0
        if observation == "none":
            return 0.0
        x, y, good, _, _ = next_state
        rock = action - FIRST_CHECK
        accuracy = self.accuracy[(x, y, rock)]
        return accuracy if (observation == "good") == bool(good >> rock & 1) else 1.0 - accuracy


if __name__ == "__main__":
    print(aippms.run(problem=RockSample(), solver="pomcp", settings={"tree_queries": 200}, trials=4, seed=1))
