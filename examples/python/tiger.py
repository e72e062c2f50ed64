"""The Tiger POMDP in Python, drawing as the C++ `tiger` plugin draws (so its trials are that plugin's)."""
import aippms

LISTEN, OPEN_LEFT, OPEN_RIGHT = range(3)


class Tiger(aippms.Problem):
    """Tiger: listen (-1) or open a door (-100 tiger, +10 treasure); 10 steps, discount 0.95."""
    name = "python_tiger"
    action_names = ["listen", "open_left", "open_right"]
    discount = 0.95
    suggested_settings = {"max_depth": 10, "rollout": "preferred", "exploration": 50.0}
    max_steps = 10

    def initial_state(self, rng):
        return (rng.bernoulli(0.5), 0)  # (tiger behind the left door, steps taken)

    def is_terminal(self, state):
        return state[1] >= 10

    def step(self, state, action, rng):
        left, steps = state
        if action == LISTEN:
            return (left, steps + 1), -1.0, left if rng.bernoulli(0.85) else not left
        reward = -100.0 if (action == OPEN_LEFT) == left else 10.0
        return (rng.bernoulli(0.5), steps + 1), reward, rng.bernoulli(0.5)

    def observation_likelihood(self, state, action, next_state, heard_left):
        if action != LISTEN:
            return 0.5
        return 0.85 if heard_left == next_state[0] else 0.15

    def preferred_actions(self, state):
        return [LISTEN]


if __name__ == "__main__":
    results = aippms.run(problem=Tiger(), solver="pomcp", settings={"tree_queries": 1000}, trials=20, seed=1)
    print(results)
