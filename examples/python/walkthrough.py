"""docs/python.md as one script: the registry, a run, its data frame, a plot, and a session loop.

    PYTHONPATH=build/python python3 examples/python/walkthrough.py [FIGURE.png]
"""
import sys

import matplotlib

matplotlib.use("Agg")  # no display needed; the figure goes to a file
import matplotlib.pyplot as plt  # noqa: E402

import aippms  # noqa: E402

# The registry: every plugin, and one solver's parameters.
for plugin in aippms.list("solver"):
    print(f"{plugin['name']:<18} {plugin['summary'][:70]}")
for p in aippms.describe("pomcp", problem="tiger")["parameters"]:
    print(f"  {p['name']:<20} {p['type']:<8} default {p['default']!s:<8} effective {p['effective']!s:<8} ({p['origin']})")

# A run: 20 trials of Tiger with POMCP, as `aippms run --problem tiger --set tree_queries=500 --trials 20`.
results = aippms.run(problem="tiger", solver="pomcp", settings={"tree_queries": 500}, trials=20, seed=1, jobs=2)
print(results)
frame = results.to_dataframe()
print(frame[["trial", "discounted_reward", "steps", "planning_ms_mean"]].describe())

# A plot: the return of every trial, and the field problem's TrSigma along one rover trajectory.
rover = aippms.run(problem="rover", solver="raster", settings={"budget": 40}, trials=3, seed=1).to_dataframe()
figure, (left, right) = plt.subplots(1, 2, figsize=(9, 3.5))
left.bar(frame["trial"], frame["discounted_reward"])
left.set(xlabel="trial", ylabel="discounted return", title="Tiger, POMCP")
for _, trial in rover.iterrows():
    right.plot(trial["trace_sigma"], label=f"trial {trial['trial']}")
right.set(xlabel="step", ylabel="TrSigma", title="rover, raster")
right.legend()
figure.tight_layout()
figure.savefig(sys.argv[1] if len(sys.argv) > 1 else "walkthrough.png")

# A session loop against the framework's own world: trial 1 of the run above, action for action.
session = aippms.Session(problem="tiger", solver="pomcp", settings={"tree_queries": 500}, seed=1, trial=1)
world = aippms.World(session)
actions = []
while not world.done():
    decision = session.act()
    step = world.step(decision["action"])
    session.observe(decision["action"], step["observation"])  # "left" or "right", as in docs/in_the_loop.md
    actions.append(decision["name"])
first = next(t for t in results.trials if t["trial"] == 1)
assert actions == first["actions"], (actions, first["actions"])
print("session loop:", " ".join(actions))
